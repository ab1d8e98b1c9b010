// RawClip playback: exact frames, the interpolated channels' pose between frames, angle
// wrap-around, clamping, errors.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "fk_test_helpers.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion::test {
namespace {

const glm::dvec3 kX(1, 0, 0), kZ(0, 0, 1);

AsfSkeleton single_bone(std::vector<Dof> dofs = {Dof::rz}, AngleUnit unit = AngleUnit::degrees) {
  AsfSkeleton asf = make_skeleton(unit);
  add_bone(asf, "bone", 0, kX, 1.0, {}, std::move(dofs));
  return asf;
}

std::vector<LocalPose> sample(const RawClip& clip, double time) {
  std::vector<LocalPose> pose(clip.bone_count());
  EXPECT_TRUE((RawSampleJob{&clip, time, pose}.Run()));
  return pose;
}

std::vector<double> sample_dofs(const RawClip& clip, double time) {
  std::vector<double> channels(clip.channel_count());
  EXPECT_TRUE((RawDofSampleJob{&clip, time, channels}.Run()));
  return channels;
}

void expect_same_rotation(const glm::dquat& actual, const glm::dquat& expected, double tolerance) {
  // q and -q are the same rotation.
  EXPECT_NEAR(std::abs(glm::dot(actual, expected)), 1.0, tolerance)
      << "actual (" << actual.w << ", " << actual.x << ", " << actual.y << ", " << actual.z
      << ") expected (" << expected.w << ", " << expected.x << ", " << expected.y << ", "
      << expected.z << ")";
}

// Random skeleton + motion: sampling at t = i / fps reproduces DofsToLocal of frame i bit for
// bit (rotations up to sign), and therefore the same world pose bit for bit.
TEST(RawClip, ReproducesEveryFrameExactly) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> angle(-200.0, 200.0);
  AsfSkeleton asf = make_skeleton();
  add_bone(asf, "a", 0, kX, 1.5, {10, 20, 30}, {Dof::rx, Dof::ry, Dof::rz});
  add_bone(asf, "b", 1, kZ, 0.5, {0, 90, 0}, {Dof::rz, Dof::tx, Dof::l});
  add_bone(asf, "c", 2, kX, 0.7, {}, {Dof::ry});
  const Skeleton skeleton(asf);
  std::vector<std::vector<double>> frames(40, std::vector<double>(skeleton.channel_count()));
  for (auto& frame : frames)
    for (double& value : frame) value = angle(random);
  const AmcMotion motion = make_motion(asf, frames);
  for (const double fps : {120.0, 30.0, 59.94, 7.0, 1000.0}) {
    const RawClip clip(skeleton, motion, fps);
    for (std::size_t frame = 0; frame < motion.frame_count; ++frame) {
      const double time = static_cast<double>(frame) / fps;
      std::vector<LocalPose> expected(skeleton.bone_count());
      ASSERT_TRUE(
          (DofsToLocalJob{&skeleton, motion.frame(frame), AngleUnit::degrees, expected}.Run()));
      const std::vector<LocalPose> actual = sample(clip, time);
      for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
        const bool same_sign = actual[b].rotation == expected[b].rotation;
        const bool negated = actual[b].rotation == -expected[b].rotation;
        EXPECT_TRUE(same_sign || negated) << "fps " << fps << " frame " << frame << " bone " << b;
        EXPECT_EQ(actual[b].translation, expected[b].translation);
        EXPECT_EQ(actual[b].added_length, expected[b].added_length);
      }
      std::vector<WorldPose> world_expected(skeleton.bone_count());
      std::vector<WorldPose> world_actual(skeleton.bone_count());
      ASSERT_TRUE((LocalToWorldJob{&skeleton, expected, world_expected}.Run()));
      ASSERT_TRUE((LocalToWorldJob{&skeleton, actual, world_actual}.Run()));
      for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
        EXPECT_EQ(world_actual[b].tip, world_expected[b].tip)
            << "fps " << fps << " frame " << frame;
        EXPECT_EQ(world_actual[b].origin, world_expected[b].origin);
      }
      const std::vector<double> channels = sample_dofs(clip, time);
      const std::span<const double> file_values = motion.frame(frame);
      EXPECT_TRUE(std::equal(channels.begin(), channels.end(), file_values.begin()));
    }
  }
}

// LocalToWorldJob with tips = false: the same frames bit for bit, and the tips left untouched.
TEST(LocalToWorld, FramesWithoutTipsAreTheSameFrames) {
  AsfSkeleton asf = make_skeleton();
  add_bone(asf, "a", 0, kX, 1.5, {10, 20, 30}, {Dof::rx, Dof::ry, Dof::rz});
  add_bone(asf, "b", 1, kZ, 0.5, {0, 90, 0}, {Dof::rz, Dof::tx, Dof::l});
  add_bone(asf, "c", 2, kX, 0.7, {}, {Dof::ry});
  const Skeleton skeleton(asf);
  std::vector<double> values(skeleton.channel_count());
  for (std::size_t c = 0; c < values.size(); ++c) values[c] = 7.0 * static_cast<double>(c) - 20.0;
  const AmcMotion motion = make_motion(asf, {values});
  const RawClip clip(skeleton, motion, 120.0);
  const std::vector<LocalPose> local = sample(clip, 0.0);
  std::vector<WorldPose> with_tips(skeleton.bone_count());
  const glm::dvec3 marker(-7.0, 8.0, -9.0);
  std::vector<WorldPose> frames_only(skeleton.bone_count(), WorldPose{.tip = marker});
  ASSERT_TRUE((LocalToWorldJob{&skeleton, local, with_tips}.Run()));
  ASSERT_TRUE((LocalToWorldJob{&skeleton, local, frames_only, false}.Run()));
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    EXPECT_EQ(frames_only[b].rotation, with_tips[b].rotation) << "bone " << b;
    EXPECT_EQ(frames_only[b].origin, with_tips[b].origin) << "bone " << b;
    EXPECT_EQ(frames_only[b].tip, marker) << "bone " << b;
    EXPECT_NE(with_tips[b].tip, marker) << "bone " << b;
  }
}

TEST(RawClip, LocatesFrameTimesExactly) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, make_motion(asf, std::vector<std::vector<double>>(
                                                    1000, std::vector<double>(7, 0.0))));
  for (std::size_t frame = 0; frame < clip.frame_count(); ++frame) {
    const RawClip::Position at = clip.locate(static_cast<double>(frame) / 120.0);
    EXPECT_EQ(at.frame, frame);
    EXPECT_EQ(at.blend, 0.0);
  }
  const RawClip::Position between = clip.locate(10.25 / 120.0);
  EXPECT_EQ(between.frame, 10u);
  EXPECT_NEAR(between.blend, 0.25, 1e-12);
}

TEST(RawClip, MidpointOfASingleAxisTurnIsHalfTheTurn) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, make_motion(asf, {{0, 0, 0, 0, 0, 0, 0}, {2, 4, 6, 0, 0, 0, 90}}));
  const std::vector<LocalPose> pose = sample(clip, 0.5 / 120.0);
  expect_same_rotation(pose[1].rotation, axis_rotation(2, std::numbers::pi / 4), 1e-15);
  expect_near(pose[0].translation, {1, 2, 3}, 1e-14, "root translation lerp");
  const std::vector<LocalPose> quarter = sample(clip, 0.25 / 120.0);
  expect_same_rotation(quarter[1].rotation, axis_rotation(2, std::numbers::pi / 8), 1e-15);
}

// An arc too wide for the series path (theta > 0.5) still interpolates exactly.
TEST(RawClip, WideArcBetweenFrames) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, make_motion(asf, {{0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0, 170}}));
  expect_same_rotation(sample(clip, 0.5 / 120.0)[1].rotation,
                       axis_rotation(2, 85.0 * std::numbers::pi / 180.0), 1e-15);
  expect_same_rotation(sample(clip, 0.3 / 120.0)[1].rotation,
                       axis_rotation(2, 51.0 * std::numbers::pi / 180.0), 1e-14);
}

// RawSampleJob composes four bones at a time: every bone of every group (each of the three
// forms of its change: the short series, the long one, std::sin for a wide change) must equal
// DofsToLocalJob of the interpolated channels.
TEST(RawClip, EveryBoneInAGroupOfFourIsTheInterpolatedDofPose) {
  AsfSkeleton asf = make_skeleton();
  for (int bone = 1; bone <= 10; ++bone) {
    std::vector<Dof> dofs = {Dof::rx, Dof::ry, Dof::rz};
    if (bone == 3 || bone == 6) dofs.push_back(Dof::l);
    add_bone(asf, "bone" + std::to_string(bone), bone - 1, kX, 0.5, {}, std::move(dofs));
  }
  add_bone(asf, "fixed", 2, kZ, 1.0, {}, {});         // no dofs: the same rotation in every frame
  add_bone(asf, "tail", 11, kZ, 0.2, {}, {Dof::rz});  // 13 bones: three groups and one more
  const Skeleton skeleton(asf);
  std::mt19937 random(20261224);
  std::uniform_real_distribution<double> angle(-40.0, 40.0);
  std::vector<std::vector<double>> frames(2, std::vector<double>(skeleton.channel_count()));
  for (std::size_t c = 0; c < skeleton.channel_count(); ++c) {
    frames[0][c] = angle(random);
    frames[1][c] = frames[0][c] + angle(random) / (c % 2 == 0 ? 20.0 : 2.0);
  }
  for (const std::size_t wide : {std::size_t{5}, std::size_t{12}})  // lane 1 and the remainder
    frames[1][skeleton.channel_offsets()[wide]] += 150.0;
  const AmcMotion motion = make_motion(asf, frames);
  const RawClip clip(skeleton, motion);
  for (const double u : {0.37, 0.5, 0.91}) {
    const std::vector<LocalPose> pose = sample(clip, u / 120.0);
    std::vector<LocalPose> expected(skeleton.bone_count());
    ASSERT_TRUE(
        (DofsToLocalJob{&skeleton, sample_dofs(clip, u / 120.0), AngleUnit::degrees, expected}
             .Run()));
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
      EXPECT_NEAR(std::abs(glm::dot(pose[b].rotation, expected[b].rotation)), 1.0, 1e-15)
          << "bone " << b;
      // The l channels here are ~25 units: a few ulps.
      expect_near(pose[b].translation, expected[b].translation, 1e-13, "translation");
      EXPECT_NEAR(pose[b].added_length, expected[b].added_length, 1e-13);
    }
  }
}

// 170 -> -170 degrees: the short way is through 180, not back through 0.
TEST(RawClip, RotationsTakeTheShortWayAcross180) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton,
                     make_motion(asf, {{0, 0, 0, 0, 0, 0, 170}, {0, 0, 0, 0, 0, 0, -170}}));
  const std::vector<LocalPose> middle = sample(clip, 0.5 / 120.0);
  expect_near(middle[1].rotation * kX, -kX, 1e-14, "x turned by 180 about z");
  expect_same_rotation(sample(clip, 0.25 / 120.0)[1].rotation,
                       axis_rotation(2, 175.0 * std::numbers::pi / 180.0), 1e-14);
}

TEST(RawClip, DofAnglesWrapTheShortWayInDegrees) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const RawClip clip(
      skeleton, make_motion(asf, {{179, 0, 0, 179, 0, 0, 179}, {-179, 0, 0, -179, 0, 0, -179}}));
  const std::vector<double> quarter = sample_dofs(clip, 0.25 / 120.0);
  const std::vector<double> middle = sample_dofs(clip, 0.5 / 120.0);
  const std::vector<double> three_quarters = sample_dofs(clip, 0.75 / 120.0);
  EXPECT_NEAR(quarter[6], 179.5, 1e-12);  // rz
  EXPECT_NEAR(std::abs(middle[6]), 180.0, 1e-12);
  EXPECT_NEAR(three_quarters[6], -179.5, 1e-12);
  EXPECT_NEAR(quarter[3], 179.5, 1e-12);  // root rx
  EXPECT_NEAR(middle[0], 0.0, 1e-12);     // tx is a distance: no wrap
  EXPECT_NEAR(quarter[0], 89.5, 1e-12);
}

TEST(RawClip, DofAnglesWrapTheShortWayInRadians) {
  const AsfSkeleton asf = single_bone({Dof::rz}, AngleUnit::radians);
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, make_motion(asf, {{0, 0, 0, 0, 0, 0, 3.1}, {0, 0, 0, 0, 0, 0, -3.1}},
                                           AngleUnit::radians));
  EXPECT_EQ(clip.angle_unit(), AngleUnit::radians);
  EXPECT_NEAR(std::abs(sample_dofs(clip, 0.5 / 120.0)[6]), std::numbers::pi, 1e-12);
  EXPECT_NEAR(sample_dofs(clip, 0.25 / 120.0)[6], 3.1 + 0.25 * (2 * std::numbers::pi - 6.2), 1e-12);
  // The pose sampler agrees with the dof sampler in angle.
  expect_near(sample(clip, 0.5 / 120.0)[1].rotation * kX, -kX, 1e-12, "x turned by pi");
}

TEST(RawClip, ClampsOutsideTheClip) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const AmcMotion motion =
      make_motion(asf, {{1, 0, 0, 0, 0, 0, 10}, {2, 0, 0, 0, 0, 0, 20}, {3, 0, 0, 0, 0, 0, 30}});
  const RawClip clip(skeleton, motion);
  EXPECT_DOUBLE_EQ(clip.duration(), 2.0 / 120.0);
  EXPECT_EQ(sample_dofs(clip, -5.0)[0], 1.0);
  EXPECT_EQ(sample_dofs(clip, 1e9)[0], 3.0);
  EXPECT_EQ(sample_dofs(clip, clip.duration())[6], 30.0);
  EXPECT_EQ(sample(clip, 100.0)[0].translation, sample(clip, clip.duration())[0].translation);
}

TEST(RawClip, SingleFrameClipIsStatic) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, make_motion(asf, {{1, 2, 3, 0, 0, 0, 45}}));
  EXPECT_EQ(clip.duration(), 0.0);
  EXPECT_EQ(sample_dofs(clip, 0.5)[6], 45.0);
}

// A bone turning 50 degrees a frame: its rotations continue the previous segment, which here
// keeps neighbouring frames in one hemisphere.
TEST(RawClip, NeighbouringFramesAreInOneHemisphere) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  std::vector<std::vector<double>> frames;
  for (int frame = 0; frame < 30; ++frame)
    frames.push_back({0, 0, 0, 0, 0, 0, frame * 50.0 - 700.0});
  const RawClip clip(skeleton, make_motion(asf, frames));
  for (std::size_t frame = 1; frame < clip.frame_count(); ++frame)
    EXPECT_GE(glm::dot(clip.frame_pose(frame - 1)[1].rotation, clip.frame_pose(frame)[1].rotation),
              0.0);
}

TEST(Slerp, MatchesTextbookFormula) {
  std::mt19937 random(99);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const glm::dquat from =
        glm::normalize(glm::dquat(normal(random), normal(random), normal(random), normal(random)));
    // Arcs from 1e-9 up to the full hemisphere, so both evaluation paths are exercised.
    const double spread = std::pow(10.0, -9.0 + 9.0 * unit(random));
    glm::dquat to = glm::normalize(
        from + spread * glm::dquat(normal(random), normal(random), normal(random), normal(random)));
    if (glm::dot(from, to) < 0.0) to = -to;
    const double u = unit(random);
    const glm::dquat actual = slerp_on_arc(from, to, slerp_arc(from, to), u);
    // Textbook slerp in long double, with the angle from chord lengths (acos(dot) is too
    // inaccurate near 1 even in long double).
    long double chord_minus = 0.0L, chord_plus = 0.0L;
    for (int i = 0; i < 4; ++i) {
      chord_minus +=
          (static_cast<long double>(from[i]) - to[i]) * (static_cast<long double>(from[i]) - to[i]);
      chord_plus +=
          (static_cast<long double>(from[i]) + to[i]) * (static_cast<long double>(from[i]) + to[i]);
    }
    const long double theta = 2.0L * std::atan2(std::sqrt(chord_minus), std::sqrt(chord_plus));
    const long double a = std::sin((1.0L - u) * theta) / std::sin(theta);
    const long double b = std::sin(u * theta) / std::sin(theta);
    for (int i = 0; i < 4; ++i)
      EXPECT_NEAR(actual[i], static_cast<double>(a * from[i] + b * to[i]), 1e-15)
          << "trial " << trial << " spread " << spread << " u " << u;
    EXPECT_NEAR(glm::length(actual), 1.0, 1e-15);
  }
  // A zero-length arc gives the end point back exactly.
  const glm::dquat q = glm::normalize(glm::dquat(1, 2, 3, 4));
  EXPECT_EQ(slerp_on_arc(q, q, slerp_arc(q, q), 0.3), q);
}

TEST(InterpolateAngle, EndsExactlyAtBothFrames) {
  EXPECT_EQ(interpolate_angle(179.0, -179.0, 0.0, AngleUnit::degrees), 179.0);
  EXPECT_EQ(interpolate_angle(179.0, -179.0, 1.0, AngleUnit::degrees), -179.0);
  EXPECT_NEAR(interpolate_angle(-179.0, 179.0, 0.25, AngleUnit::degrees), -179.5, 1e-12);
  EXPECT_NEAR(interpolate_angle(10.0, 30.0, 0.5, AngleUnit::degrees), 20.0, 1e-12);
  // Across 0/360: written relative to the nearer frame value.
  EXPECT_NEAR(interpolate_angle(350.0, 10.0, 0.25, AngleUnit::degrees), 355.0, 1e-12);
  EXPECT_NEAR(interpolate_angle(350.0, 10.0, 0.75, AngleUnit::degrees), 5.0, 1e-12);
  EXPECT_NEAR(shortest_angle_difference(0.0, 720.0 + 90.0, AngleUnit::degrees), 90.0, 1e-12);
}

TEST(RawClip, RejectsMismatchedMotion) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  AmcMotion motion = make_motion(asf, {{0, 0, 0, 0, 0, 0, 0}});
  AmcMotion fewer_channels = motion;
  fewer_channels.channels_per_frame = 6;
  EXPECT_THROW(RawClip(skeleton, fewer_channels), std::invalid_argument);
  AmcMotion no_frames = make_motion(asf, {});
  EXPECT_THROW(RawClip(skeleton, no_frames), std::invalid_argument);
  AmcMotion short_values = motion;
  short_values.values.pop_back();
  EXPECT_THROW(RawClip(skeleton, short_values), std::invalid_argument);
  EXPECT_THROW(RawClip(skeleton, motion, 0.0), std::invalid_argument);
  EXPECT_THROW(RawClip(skeleton, motion, std::nan("")), std::invalid_argument);
}

TEST(RawClip, NonFiniteValueNamesFrameAndChannel) {
  const AsfSkeleton asf = single_bone();
  const Skeleton skeleton(asf);
  const AmcMotion motion =
      make_motion(asf, {{0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0, std::nan("")}});
  try {
    RawClip clip(skeleton, motion);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("frame 1 (0-based), bone 'bone' rz"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace mocap::motion::test
