// Time derivatives of the loop's samplers: the periodic splines' derivatives through the root
// path (heading, swing, the turning or straight travel) and the channels, against high-order
// finite differences of the values, at any time (before the cycle's start, many cycles on).

#include <array>
#include <cmath>
#include <vector>
#include "mocap/motion/loop_builder.hpp"

#include <gtest/gtest.h>

#include "../rate_test_support.hpp"
#include "loop_test_support.hpp"

namespace mocap::motion::test {
namespace {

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
  expect_local_rates_follow_the_chain_rule(
      run.skeleton, kTimes, 1e-4,
      [&](double t, std::span<LocalPose> local, std::span<LocalPoseRate> rates) {
        return LoopSampleJob{&run.loop, t, local, rates}.Run();
      });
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
