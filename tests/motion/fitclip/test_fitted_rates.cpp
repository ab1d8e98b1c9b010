// Time derivatives of the fitted clip's samplers: the quantized splines' own derivative
// (QuantizedChannels::rate) and the chain rule through FittedSampleJob, against high-order
// finite differences of the values.

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "../rate_test_support.hpp"
#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

struct FittedRun {
  LoadedClip loaded = synthetic_clip(SynthKind::run, 1.5);
  Skeleton skeleton{loaded.asf};
  FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});

  // Times between the knots of every channel (knot spacing differs per channel, so avoid the
  // uniform grid of each by picking random times and a step far below any span).
  std::vector<double> times() const {
    std::mt19937 random(42);
    std::uniform_real_distribution<double> time(0.01, fitted.duration() - 0.01);
    std::vector<double> out(40);
    for (double& t : out) t = time(random);
    return out;
  }
};

TEST(FittedRates, ChannelRatesAreTheSplineDerivative) {
  const FittedRun run;
  const QuantizedChannels& channels = run.fitted.channels();
  std::vector<double> values(channels.channel_count()), rates(channels.channel_count());
  for (const double t : run.times()) {
    ASSERT_TRUE((FittedDofSampleJob{&run.fitted, t, values, rates}.Run()));
    const auto sampled = [&](double at) {
      std::vector<double> v(channels.channel_count());
      EXPECT_TRUE((FittedDofSampleJob{&run.fitted, at, v}.Run()));
      return v;
    };
    const std::vector<double> expected = central_difference(sampled, t, 1e-5);
    const std::vector<double> plain = sampled(t);
    for (std::size_t c = 0; c < rates.size(); ++c) {
      EXPECT_EQ(values[c], plain[c]);
      EXPECT_NEAR(rates[c], expected[c], 1e-6 * (1.0 + std::abs(expected[c])))
          << "t " << t << " channel " << c;
      EXPECT_EQ(rates[c], channels.rate(c, t));
    }
  }
  // A moving channel really moves (the test would pass on zeros otherwise).
  double largest = 0.0;
  for (std::size_t c = 0; c < rates.size(); ++c) largest = std::max(largest, std::abs(rates[c]));
  EXPECT_GT(largest, 10.0);
}

TEST(FittedRates, LocalRatesFollowTheChainRule) {
  const FittedRun run;
  expect_local_rates_follow_the_chain_rule(
      run.skeleton, run.times(), 1e-5,
      [&](double t, std::span<LocalPose> local, std::span<LocalPoseRate> rates) {
        return FittedSampleJob{&run.fitted, t, local, rates}.Run();
      });
}

// At the clip ends the rate is the spline's one-sided derivative, not 0.
TEST(FittedRates, EndsHaveTheOneSidedDerivative) {
  const FittedRun run;
  const QuantizedChannels& channels = run.fitted.channels();
  const double end = run.fitted.duration();
  const double h = 1e-5;
  for (std::size_t c = 0; c < channels.channel_count(); ++c) {
    const auto value = [&](double t) { return channels.value(c, t); };
    const double start_slope = (-25 * value(0) + 48 * value(h) - 36 * value(2 * h) +
                                16 * value(3 * h) - 3 * value(4 * h)) /
                               (12 * h);
    const double end_slope = (25 * value(end) - 48 * value(end - h) + 36 * value(end - 2 * h) -
                              16 * value(end - 3 * h) + 3 * value(end - 4 * h)) /
                             (12 * h);
    EXPECT_NEAR(channels.rate(c, 0.0), start_slope, 1e-6 * (1.0 + std::abs(start_slope))) << c;
    EXPECT_NEAR(channels.rate(c, end), end_slope, 1e-6 * (1.0 + std::abs(end_slope))) << c;
  }
}

}  // namespace
}  // namespace mocap::motion::test
