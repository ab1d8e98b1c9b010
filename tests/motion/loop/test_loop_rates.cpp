// Time derivatives of the loop's samplers: the periodic splines' derivatives through the root
// path (heading, swing, the turning or straight travel) and the channels, against high-order
// finite differences of the values, at any time (before the cycle's start, many cycles on).

#include <array>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_support.hpp"

namespace mocap::motion::test {
namespace {

constexpr double kFps = 125.0;  // the synthetic run's stride is 90 frames at 125 fps

struct LoopedRun {
  LoadedClip loaded;
  Skeleton skeleton;
  RawClip raw;
  LoopClip loop;
  explicit LoopedRun(double degrees_per_second)
      : loaded(make(degrees_per_second)),
        skeleton(loaded.asf),
        raw(skeleton, loaded.motion, kFps),
        loop(build_loop_clip(skeleton, raw, 10, 100)) {}
  static LoadedClip make(double degrees_per_second) {
    LoadedClip out;
    out.asf = make_synthetic_skeleton();
    out.motion = make_synthetic_motion(out.asf, SynthKind::run, 3.0, kFps);
    if (degrees_per_second != 0.0) add_constant_turn(out.motion, degrees_per_second, kFps);
    return out;
  }
};

template <typename F>
auto central_difference(const F& f, double t, double h) {
  const auto a = f(t - 3 * h), b = f(t - 2 * h), c = f(t - h), d = f(t + h), e = f(t + 2 * h),
             g = f(t + 3 * h);
  auto out = a;
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = (-a[i] + 9 * b[i] - 45 * c[i] + 45 * d[i] - 9 * e[i] + g[i]) / (60 * h);
  return out;
}

constexpr double kTimes[] = {-2.37, -0.01, 0.0, 0.313, 0.72, 5.0, 123.4};

TEST(LoopRates, RootRateIsTheDerivativeOfTheRootMotion) {
  for (const double turn : {0.0, 20.0}) {
    const LoopedRun run(turn);
    ASSERT_EQ(run.loop.report().turning, turn != 0.0);
    for (const double t : kTimes) {
      const auto motion = [&](double at) {
        const LoopRootMotion m = run.loop.root_motion(at);
        return std::array<double, 8>{m.position.x, m.position.y, m.position.z, m.heading,
                                     m.rotation.x, m.rotation.y, m.rotation.z, m.rotation.w};
      };
      const auto expected = central_difference(motion, t, 1e-4);
      const LoopRootMotion r = run.loop.root_rate(t);
      const std::array<double, 8> got{r.position.x, r.position.y, r.position.z, r.heading,
                                      r.rotation.x, r.rotation.y, r.rotation.z, r.rotation.w};
      for (std::size_t k = 0; k < 8; ++k)
        EXPECT_NEAR(got[k], expected[k], 1e-6 * (1.0 + std::abs(expected[k])))
            << "turn " << turn << " t " << t << " component " << k;
    }
  }
}

TEST(LoopRates, LocalRatesFollowTheChainRule) {
  const LoopedRun run(20.0);
  const std::size_t bones = run.loop.bone_count();
  std::vector<LocalPose> values(bones), plain(bones);
  std::vector<LocalPoseRate> rates(bones);
  for (const double t : kTimes) {
    ASSERT_TRUE((LoopSampleJob{&run.loop, t, values, rates}.Run()));
    ASSERT_TRUE((LoopSampleJob{&run.loop, t, plain}.Run()));
    for (std::size_t b = 0; b < bones; ++b) {
      EXPECT_EQ(values[b].rotation, plain[b].rotation) << b;
      EXPECT_EQ(values[b].translation, plain[b].translation) << b;
      const auto pose = [&](double at) {
        std::vector<LocalPose> local(bones);
        EXPECT_TRUE((LoopSampleJob{&run.loop, at, local}.Run()));
        const LocalPose& p = local[b];
        return std::array<double, 7>{p.rotation.x,    p.rotation.y,    p.rotation.z,   p.rotation.w,
                                     p.translation.x, p.translation.y, p.translation.z};
      };
      const auto expected = central_difference(pose, t, 1e-4);
      const LocalPoseRate& r = rates[b];
      const std::array<double, 7> got{r.rotation.x,   r.rotation.y,    r.rotation.z,
                                      r.rotation.w,   r.translation.x, r.translation.y,
                                      r.translation.z};
      for (std::size_t k = 0; k < 7; ++k)
        EXPECT_NEAR(got[k], expected[k], 1e-6 * (1.0 + std::abs(expected[k])))
            << "t " << t << " bone " << run.skeleton.bone_name(b) << " component " << k;
    }
  }
}

// The root's Euler angle rates too (its channels come from decomposing the accumulated root
// rotation), away from the decomposition's singularity.
TEST(LoopRates, DofRatesAreTheDerivativeOfTheDofValues) {
  const LoopedRun run(20.0);
  const std::size_t n = run.skeleton.channel_count();
  std::vector<double> values(n), rates(n);
  for (const double t : kTimes) {
    ASSERT_TRUE((LoopDofSampleJob{&run.loop, t, values, rates}.Run()));
    const auto sampled = [&](double at) {
      std::vector<double> v(n);
      EXPECT_TRUE((LoopDofSampleJob{&run.loop, at, v}.Run()));
      return v;
    };
    const std::vector<double> expected = central_difference(sampled, t, 1e-4);
    const std::vector<double> plain = sampled(t);
    for (std::size_t c = 0; c < n; ++c) {
      EXPECT_EQ(values[c], plain[c]);
      EXPECT_NEAR(rates[c], expected[c], 1e-6 * (1.0 + std::abs(expected[c])))
          << "t " << t << " channel " << c;
    }
  }
}

}  // namespace
}  // namespace mocap::motion::test
