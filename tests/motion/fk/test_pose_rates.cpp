// Time derivatives of the raw samplers and of forward kinematics (the `rates` spans of the
// jobs): analytic, checked against high-order finite differences of the values, and the raw
// rule that every kind at a time is one pose (RawSampleJob = DofsToLocalJob of
// RawDofSampleJob's channels).

#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../rate_test_support.hpp"
#include "fk_test_helpers.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

const glm::dvec3 kX(1, 0, 0), kY(0, 1, 0), kZ(0, 0, 1);

// A skeleton with every kind of bone the raw sampler groups differently: the usual x-y-z,
// x-z, y-z, x, y and z sequences, an unusual z-x-y order, a repeated axis, translation and
// length dofs (and a child of a bone with a length dof), and a bone without dofs.
AsfSkeleton mixed_skeleton() {
  AsfSkeleton asf = make_skeleton();
  add_bone(asf, "xyz", 0, kX, 1.5, {10, 20, 30}, {Dof::rx, Dof::ry, Dof::rz});
  add_bone(asf, "xz", 1, kZ, 0.8, {0, 90, 0}, {Dof::rx, Dof::rz});
  add_bone(asf, "yz", 2, kY, 0.6, {-30, 0, 45}, {Dof::ry, Dof::rz});
  add_bone(asf, "x", 3, kX, 0.5, {5, 0, 0}, {Dof::rx});
  add_bone(asf, "y", 4, kZ, 0.4, {}, {Dof::ry});
  add_bone(asf, "z", 5, kY, 0.3, {0, 0, 60}, {Dof::rz});
  add_bone(asf, "zxy", 1, kY, 0.7, {15, -25, 35}, {Dof::rz, Dof::rx, Dof::ry});
  add_bone(asf, "twice", 7, kX, 0.9, {}, {Dof::rx, Dof::ry, Dof::rx});
  add_bone(asf, "moving", 8, kZ, 0.5, {0, 45, 0}, {Dof::rz, Dof::tx, Dof::ty, Dof::l});
  add_bone(asf, "after_length", 9, kX, 0.6, {}, {Dof::ry});
  add_bone(asf, "fixed", 10, kZ, 0.2, {}, {});
  add_bone(asf, "xyz2", 0, kY, 1.1, {}, {Dof::rx, Dof::ry, Dof::rz});
  add_bone(asf, "x2", 12, kX, 0.3, {}, {Dof::rx});
  return asf;
}

// Random frames: angles anywhere (so channels wrap across +-180 between frames), changes from
// tiny to wide (beyond the series' range), translations and lengths small.
std::vector<std::vector<double>> random_frames(const Skeleton& skeleton, std::size_t count,
                                               unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> angle(-180.0, 180.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<std::vector<double>> frames(count, std::vector<double>(skeleton.channel_count()));
  for (std::size_t c = 0; c < skeleton.channel_count(); ++c) {
    const bool is_angle = skeleton.channel_dofs()[c] == Dof::rx ||
                          skeleton.channel_dofs()[c] == Dof::ry ||
                          skeleton.channel_dofs()[c] == Dof::rz;
    const double step = c % 5 == 0 ? 120.0 : c % 3 == 0 ? 20.0 : 2.0;  // degrees per frame
    frames[0][c] = is_angle ? angle(random) : unit(random);
    for (std::size_t f = 1; f < count; ++f)
      frames[f][c] = is_angle ? std::remainder(frames[f - 1][c] + step * unit(random), 360.0)
                              : frames[f - 1][c] + 0.1 * unit(random);
  }
  return frames;
}

struct RawFixture {
  AsfSkeleton asf = mixed_skeleton();
  Skeleton skeleton{asf};
  AmcMotion motion = make_motion(asf, random_frames(skeleton, 12, 20261224));
  RawClip clip{skeleton, motion, 120.0};

  std::vector<double> channels(double t) const {
    std::vector<double> out(clip.channel_count());
    EXPECT_TRUE((RawDofSampleJob{&clip, t, out}.Run()));
    return out;
  }
  std::vector<LocalPose> local(double t) const {
    std::vector<LocalPose> out(clip.bone_count());
    EXPECT_TRUE((RawSampleJob{&clip, t, out}.Run()));
    return out;
  }
};

// Fourth-order one-sided (forward, or with h < 0 backward) difference.
template <typename F>
auto one_sided_difference(const F& f, double t, double h) {
  const auto a = f(t), b = f(t + h), c = f(t + 2 * h), d = f(t + 3 * h), e = f(t + 4 * h);
  auto out = a;
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = (-25 * a[i] + 48 * b[i] - 36 * c[i] + 16 * d[i] - 3 * e[i]) / (12 * h);
  return out;
}

// Between frames the local poses are DofsToLocalJob of the dof sampler's channels: every kind
// describes one pose. (Slerp of the frames' rotations would differ for bones with two or more
// rotation axes, by up to a few 1e-2 rad for these changes.)
TEST(RawPoseRule, LocalPosesAreForwardKinematicsOfTheDofValues) {
  const RawFixture fixture;
  std::mt19937 random(5);
  std::uniform_real_distribution<double> time(0.0, fixture.clip.duration());
  double worst = 0.0;
  for (int trial = 0; trial < 400; ++trial) {
    const double t = time(random);
    const std::vector<double> channels = fixture.channels(t);
    std::vector<LocalPose> expected(fixture.skeleton.bone_count());
    ASSERT_TRUE((DofsToLocalJob{&fixture.skeleton, channels, AngleUnit::degrees, expected}.Run()));
    const std::vector<LocalPose> actual = fixture.local(t);
    for (std::size_t b = 0; b < expected.size(); ++b) {
      // q and -q are the same rotation.
      worst = std::max(worst, std::min(glm::length(actual[b].rotation - expected[b].rotation),
                                       glm::length(actual[b].rotation + expected[b].rotation)));
      worst = std::max(worst, glm::length(actual[b].translation - expected[b].translation));
      worst = std::max(worst, std::abs(actual[b].added_length - expected[b].added_length));
    }
  }
  EXPECT_LT(worst, 1e-13);
}

// q(t) never jumps to -q at a frame: the rotation a segment arrives at is the frame's.
TEST(RawPoseRule, LocalRotationsAreContinuousAcrossFrames) {
  const RawFixture fixture;
  for (std::size_t frame = 1; frame < fixture.clip.frame_count(); ++frame) {
    const double t = fixture.clip.frame_time(frame);
    const std::vector<LocalPose> at = fixture.local(t);
    const std::vector<LocalPose> before = fixture.local(t - 1e-9);
    for (std::size_t b = 0; b < at.size(); ++b)
      EXPECT_LT(glm::length(at[b].rotation - before[b].rotation), 1e-5)
          << "frame " << frame << " bone " << fixture.skeleton.bone_name(b);
  }
}

TEST(RawRates, DofRatesAreTheSegmentSlopeWithTheStartingSegmentAtFrames) {
  const RawFixture fixture;
  const RawClip& clip = fixture.clip;
  std::vector<double> values(clip.channel_count()), rates(clip.channel_count());
  const std::size_t last = clip.frame_count() - 1;
  for (std::size_t frame = 0; frame <= last; ++frame) {
    const std::size_t segment = frame < last ? frame : last - 1;
    const std::span<const double> deltas = clip.segment_deltas(segment);
    for (const double offset : {0.0, 0.3, 0.5, 0.97}) {
      if (frame == last && offset > 0.0) continue;
      const double t = (static_cast<double>(frame) + offset) / clip.fps();
      ASSERT_TRUE((RawDofSampleJob{&clip, t, values, rates}.Run()));
      for (std::size_t c = 0; c < rates.size(); ++c)
        EXPECT_DOUBLE_EQ(rates[c], deltas[c] * clip.fps())
            << "frame " << frame << " + " << offset << " channel " << c;
    }
  }
  // Between frames the dof values are linear, so their slope is also the finite difference.
  const double t = 4.4 / clip.fps();
  const auto sampled = [&](double at) { return fixture.channels(at); };
  const std::vector<double> difference = central_difference(sampled, t, 1e-5);
  ASSERT_TRUE((RawDofSampleJob{&clip, t, values, rates}.Run()));
  for (std::size_t c = 0; c < rates.size(); ++c)
    EXPECT_NEAR(rates[c], difference[c], 1e-6 * (1.0 + std::abs(rates[c]))) << c;
  // Angles take the short way: a channel from 179 to -179 moves +2 per frame, not -358.
  for (std::size_t c = 0; c < rates.size(); ++c)
    EXPECT_LE(std::abs(rates[c]), 180.0 * clip.fps()) << c;
}

TEST(RawRates, LocalRatesAreTheDerivativeInsideEachSegment) {
  const RawFixture fixture;
  const RawClip& clip = fixture.clip;
  std::vector<LocalPose> values(clip.bone_count());
  std::vector<LocalPoseRate> rates(clip.bone_count());
  const double h = 1e-3 / clip.fps();  // the differences stay inside the segment
  for (std::size_t frame = 0; frame + 1 < clip.frame_count(); ++frame)
    for (const double offset : {0.1, 0.5, 0.9}) {
      const double t = (static_cast<double>(frame) + offset) / clip.fps();
      ASSERT_TRUE((RawSampleJob{&clip, t, values, rates}.Run()));
      for (std::size_t b = 0; b < values.size(); ++b) {
        const auto pose = [&](double at) { return flat(fixture.local(at)[b]); };
        const auto expected = central_difference(pose, t, h);
        const auto got = flat(rates[b]);
        for (std::size_t k = 0; k < 8; ++k)
          EXPECT_NEAR(got[k], expected[k], 1e-6 * (1.0 + std::abs(expected[k])))
              << "frame " << frame << " + " << offset << " bone " << fixture.skeleton.bone_name(b)
              << " component " << k;
      }
      // The same values with and without rates.
      const std::vector<LocalPose> plain = fixture.local(t);
      for (std::size_t b = 0; b < values.size(); ++b) EXPECT_EQ(flat(plain[b]), flat(values[b]));
    }
}

// At a frame time: the frame itself, and the rates of the segment that starts there (the last
// frame: of the one that ends there), i.e. the one-sided derivative from that side.
TEST(RawRates, AtAFrameTheRatesAreTheStartingSegmentsSlope) {
  const RawFixture fixture;
  const RawClip& clip = fixture.clip;
  std::vector<LocalPose> values(clip.bone_count());
  std::vector<LocalPoseRate> rates(clip.bone_count());
  const double h = 1e-3 / clip.fps();
  const std::size_t last = clip.frame_count() - 1;
  for (const std::size_t frame : {std::size_t{0}, std::size_t{5}, last}) {
    const double t = clip.frame_time(frame);
    ASSERT_TRUE((RawSampleJob{&clip, t, values, rates}.Run()));
    const std::span<const LocalPose> exact = clip.frame_pose(frame);
    for (std::size_t b = 0; b < values.size(); ++b) {
      EXPECT_EQ(flat(values[b]), flat(exact[b])) << "frame " << frame << " bone " << b;
      const auto pose = [&](double at) { return flat(fixture.local(at)[b]); };
      const auto expected = one_sided_difference(pose, t, frame < last ? h : -h);
      const auto got = flat(rates[b]);
      for (std::size_t k = 0; k < 8; ++k)
        EXPECT_NEAR(got[k], expected[k], 1e-5 * (1.0 + std::abs(expected[k])))
            << "frame " << frame << " bone " << fixture.skeleton.bone_name(b) << " component " << k;
    }
  }
}

TEST(RawRates, OneFrameClipHasZeroRates) {
  const AsfSkeleton asf = mixed_skeleton();
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, make_motion(asf, random_frames(skeleton, 1, 3)));
  std::vector<LocalPose> values(clip.bone_count());
  std::vector<LocalPoseRate> rates(clip.bone_count(), LocalPoseRate{.added_length = 7.0});
  std::vector<double> channels(clip.channel_count()), channel_rates(clip.channel_count(), 7.0);
  ASSERT_TRUE((RawSampleJob{&clip, 0.0, values, rates}.Run()));
  ASSERT_TRUE((RawDofSampleJob{&clip, 0.0, channels, channel_rates}.Run()));
  for (const LocalPoseRate& rate : rates) EXPECT_EQ(flat(rate), (std::array<double, 8>{}));
  for (const double rate : channel_rates) EXPECT_EQ(rate, 0.0);
}

// The chain rule through the Acclaim equations: channels moving along smooth curves, their
// rates into DofsToLocalJob and LocalToWorldJob, against differences of the world poses.
TEST(ForwardKinematicsRates, WorldRatesAreTheDerivativeOfTheWorldPose) {
  const AsfSkeleton asf = mixed_skeleton();
  const Skeleton skeleton(asf);
  const std::size_t n = skeleton.channel_count();
  std::mt19937 random(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<double> a(n), b(n), c(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = 100.0 * unit(random);
    b[i] = 200.0 * unit(random);
    c[i] = 3.0 * unit(random);
  }
  const auto channels = [&](double t) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = a[i] + b[i] * std::sin(t + c[i]);
    return v;
  };
  const auto channel_rates = [&](double t) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = b[i] * std::cos(t + c[i]);
    return v;
  };
  const auto world_at = [&](double t) {
    std::vector<LocalPose> local(skeleton.bone_count());
    std::vector<WorldPose> world(skeleton.bone_count());
    const std::vector<double> v = channels(t);
    EXPECT_TRUE((DofsToLocalJob{&skeleton, v, AngleUnit::degrees, local}.Run()));
    EXPECT_TRUE((LocalToWorldJob{&skeleton, local, world}.Run()));
    return world;
  };
  for (const double t : {0.0, 0.4, 1.3, 2.9}) {
    const std::vector<double> v = channels(t);
    const std::vector<double> dv = channel_rates(t);
    std::vector<LocalPose> local(skeleton.bone_count());
    std::vector<LocalPoseRate> local_rates(skeleton.bone_count());
    std::vector<LocalPose> plain_local(skeleton.bone_count());
    ASSERT_TRUE((DofsToLocalJob{&skeleton, v, AngleUnit::degrees, local, dv, local_rates}.Run()));
    ASSERT_TRUE((DofsToLocalJob{&skeleton, v, AngleUnit::degrees, plain_local}.Run()));
    std::vector<WorldPose> world(skeleton.bone_count());
    std::vector<WorldPoseRate> world_rates(skeleton.bone_count());
    ASSERT_TRUE((LocalToWorldJob{&skeleton, local, world, true, local_rates, world_rates}.Run()));
    const std::vector<WorldPose> plain_world = world_at(t);
    for (std::size_t bone = 0; bone < skeleton.bone_count(); ++bone) {
      const std::string name = skeleton.bone_name(bone);
      EXPECT_EQ(flat(local[bone]), flat(plain_local[bone])) << name;  // rates change no value
      EXPECT_EQ(world[bone].rotation, plain_world[bone].rotation) << name;
      EXPECT_EQ(world[bone].tip, plain_world[bone].tip) << name;
      const auto world_flat = [&](double at) {
        const WorldPose p = world_at(at)[bone];
        return std::array<double, 10>{p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w,
                                      p.origin.x,   p.origin.y,   p.origin.z,   p.tip.x,
                                      p.tip.y,      p.tip.z};
      };
      const auto expected = central_difference(world_flat, t, 1e-3);
      const WorldPoseRate& r = world_rates[bone];
      const std::array<double, 10> got{r.rotation.x, r.rotation.y, r.rotation.z, r.rotation.w,
                                       r.origin.x,   r.origin.y,   r.origin.z,   r.tip.x,
                                       r.tip.y,      r.tip.z};
      for (std::size_t k = 0; k < 10; ++k)
        EXPECT_NEAR(got[k], expected[k], 1e-8 * (1.0 + std::abs(expected[k])))
            << "t " << t << " bone " << name << " component " << k;
      // rotation' = 0.5 (0, angular) rotation
      const glm::dquat spin =
          0.5 * glm::dquat(0.0, r.angular.x, r.angular.y, r.angular.z) * world[bone].rotation;
      EXPECT_LT(glm::length(spin - r.rotation), 1e-12 * (1.0 + glm::length(r.rotation))) << name;
    }
  }
}

TEST(ForwardKinematicsRates, RateSpansMustMatch) {
  const AsfSkeleton asf = mixed_skeleton();
  const Skeleton skeleton(asf);
  std::vector<double> v(skeleton.channel_count(), 0.0), dv(skeleton.channel_count(), 0.0);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<LocalPoseRate> rates(skeleton.bone_count()), short_rates(1);
  std::vector<WorldPose> world(skeleton.bone_count());
  std::vector<WorldPoseRate> world_rates(skeleton.bone_count());
  EXPECT_FALSE((DofsToLocalJob{&skeleton, v, AngleUnit::degrees, local, {}, rates}.Validate()));
  EXPECT_FALSE(
      (DofsToLocalJob{&skeleton, v, AngleUnit::degrees, local, dv, short_rates}.Validate()));
  EXPECT_FALSE((LocalToWorldJob{&skeleton, local, world, true, rates, {}}.Validate()));
  EXPECT_TRUE((LocalToWorldJob{&skeleton, local, world, true, rates, world_rates}.Validate()));
  const RawClip clip(skeleton, make_motion(asf, random_frames(skeleton, 3, 1)));
  EXPECT_FALSE((RawSampleJob{&clip, 0.0, local, short_rates}.Validate()));
}

}  // namespace
}  // namespace mocap::motion::test
