#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/spline_refine.hpp"
#include "spline_test_signals.hpp"

namespace mocap::motion {
namespace {

constexpr double kDt = 1.0 / 120.0;

std::vector<double> spiky_channel(std::size_t count) {
  std::vector<double> values = test::mocap_like_channel(count, kDt, 5, 0.05);
  // Isolated spikes and a step: features a uniform fit smears.
  values[100] += 8.0;
  values[101] -= 5.0;
  values[517] += 12.0;
  for (std::size_t i = 700; i < count; ++i) values[i] += 15.0;
  return values;
}

TEST(SplineRefine, HitsTheToleranceOnSpikyNoisyData) {
  const std::vector<double> values = spiky_channel(1000);
  const UniformSamples samples{0.0, kDt, values};
  for (const double tolerance : {1.0, 0.2, 0.06}) {
    const ToleranceFit fit = fit_to_tolerance(samples, tolerance);
    EXPECT_LE(fit.max_error, tolerance) << "tolerance " << tolerance;
    EXPECT_DOUBLE_EQ(fit.max_error, max_abs_error(fit.spline, samples));
    EXPECT_LE(fit.spline.control_point_count(), values.size());
    if (tolerance >= 0.2) {
      // Knots go where the error is: far fewer control points than samples.
      EXPECT_FALSE(fit.interpolated);
      EXPECT_LT(fit.spline.control_point_count(), values.size() / 2) << tolerance;
    }
  }
}

TEST(SplineRefine, RefinementIsLocal) {
  // Smooth everywhere except one spike: the extra knots crowd around the spike.
  std::vector<double> values = test::mocap_like_channel(1200, kDt, 9, 0.0);
  values[600] += 10.0;
  const UniformSamples samples{0.0, kDt, values};
  const ToleranceFit fit = fit_to_tolerance(samples, 0.01);
  ASSERT_LE(fit.max_error, 0.01);
  ASSERT_FALSE(fit.interpolated);
  const double spike_time = samples.time(600);
  std::size_t near = 0;
  for (const double knot : fit.spline.interior_knots())
    if (std::abs(knot - spike_time) < 0.2) ++near;
  const double share_of_time = 0.4 / samples.t1();
  EXPECT_GT(static_cast<double>(near),
            3.0 * share_of_time * static_cast<double>(fit.spline.interior_knots().size()));
}

TEST(SplineRefine, TinyToleranceEndsAtExactInterpolation) {
  const std::vector<double> values = test::mocap_like_channel(200, kDt, 2, 0.5);
  const UniformSamples samples{0.0, kDt, values};
  const ToleranceFit fit = fit_to_tolerance(samples, 1e-9);
  EXPECT_TRUE(fit.interpolated);
  EXPECT_EQ(fit.spline.control_point_count(), values.size());
  EXPECT_LE(fit.max_error, 1e-9);
}

TEST(SplineRefine, FewSamplesStillMeetTheTolerance) {
  for (const std::size_t count : {2u, 3u, 4u, 6u}) {
    const std::vector<double> values = test::mocap_like_channel(count, 0.1, 4, 1.0);
    const UniformSamples samples{0.0, 0.1, values};
    const ToleranceFit fit = fit_to_tolerance(samples, 1e-8);
    EXPECT_LE(fit.max_error, 1e-8) << count;
  }
}

TEST(SplineRefine, PerChannelTolerancesOnAClip) {
  std::vector<std::vector<double>> data;
  for (unsigned c = 0; c < 6; ++c) data.push_back(test::mocap_like_channel(900, kDt, 20 + c, 0.02));
  ChannelGrid grid{0.0, kDt, {}};
  for (const auto& channel : data) grid.channels.emplace_back(channel);
  const std::vector<double> tolerances = {0.05, 0.1, 0.5, 0.05, 1.0, 0.2};
  const RefineResult result = fit_to_tolerances(grid, tolerances);
  ASSERT_TRUE(result.satisfied());
  ASSERT_EQ(result.splines.size(), 6u);
  for (std::size_t c = 0; c < 6; ++c)
    EXPECT_LE(max_abs_error(result.splines[c], grid.channel(c)), tolerances[c]) << c;
  // Looser tolerances need fewer control points.
  EXPECT_LT(result.splines[4].control_point_count(), result.splines[0].control_point_count());
  EXPECT_GT(result.rounds, 1u);
}

TEST(SplineRefine, CallbackChoosesChannelsAndFrames) {
  // Demand only on channel 1 in the second half: channel 0 keeps its initial knots, and
  // channel 1 gains knots only in the second half.
  const std::vector<double> a = test::mocap_like_channel(800, kDt, 1, 0.3);
  const std::vector<double> b = test::mocap_like_channel(800, kDt, 2, 0.3);
  ChannelGrid grid{0.0, kDt, {a, b}};
  RefineOptions options;
  options.initial_control_points = 20;
  const double half = grid.t0 + kDt * 400;
  const DemandFn demand_fn = [&](std::span<const CubicBSpline> fits, RefineDemand& demand) {
    ASSERT_EQ(fits.size(), 2u);
    for (std::size_t f = 400; f < demand.frame_count(); ++f)
      demand.at(1, f) = std::abs(fits[1].value(grid.t0 + kDt * f) - b[f]) / 0.5;
  };
  const RefineResult result = refine(grid, demand_fn, options);
  EXPECT_TRUE(result.satisfied());
  EXPECT_EQ(result.splines[0].control_point_count(), 20u);
  const auto knots = result.splines[1].interior_knots();
  const auto first_half =
      std::count_if(knots.begin(), knots.end(), [&](double k) { return k < half - 0.1; });
  EXPECT_LE(first_half, 9);  // the initial uniform knots there, nothing added
  EXPECT_GT(result.splines[1].control_point_count(), 25u);
  EXPECT_FALSE(result.interpolated[1]);
}

TEST(SplineRefine, FrameErrorsAreBlamedOnTheWorstWeightedChannel) {
  // A "world" error: weighted sum of channel residuals, as a linearised FK error would be.
  const std::vector<double> a = test::mocap_like_channel(600, kDt, 31, 0.1);
  const std::vector<double> b = test::mocap_like_channel(600, kDt, 32, 0.1);
  const std::vector<double> c = test::mocap_like_channel(600, kDt, 33, 0.1);
  ChannelGrid grid{0.0, kDt, {a, b, c}};
  const std::vector<double> weights = {1.0, 0.1, 0.0};  // channel 2 has no effect at all
  const FrameErrorFn world_error = [&](std::span<const CubicBSpline> fits,
                                       std::span<double> errors) {
    for (std::size_t f = 0; f < errors.size(); ++f) {
      errors[f] = 0.0;
      for (std::size_t ch = 0; ch < 3; ++ch)
        errors[f] += weights[ch] * std::abs(fits[ch].value(kDt * f) - grid.channels[ch][f]);
    }
  };
  const double tolerance = 0.15;
  RefineOptions options;
  options.initial_control_points = 12;
  const RefineResult result =
      refine(grid, blame_weighted_residuals(grid, world_error, tolerance, weights), options);
  ASSERT_TRUE(result.satisfied());
  std::vector<double> errors(600);
  world_error(result.splines, errors);
  EXPECT_LE(*std::max_element(errors.begin(), errors.end()), tolerance);
  // The weightless channel is never refined; the heavy one needs the most.
  EXPECT_EQ(result.splines[2].control_point_count(), 12u);
  EXPECT_GT(result.splines[0].control_point_count(), result.splines[1].control_point_count());
}

TEST(SplineRefine, RejectsBadInput) {
  const std::vector<double> good = test::mocap_like_channel(50, kDt, 1, 0.0);
  const std::vector<double> short_channel = {1.0, 2.0, 3.0};
  const std::vector<double> with_nan = {1.0, NAN, 3.0};
  const auto message = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "no std::invalid_argument";
  };
  const UniformSamples samples{0.0, kDt, good};
  for (const double tolerance : {0.0, -1.0, std::nan(""), HUGE_VAL})
    EXPECT_NE(message([&] { fit_to_tolerance(samples, tolerance); }).find("tolerance"),
              std::string::npos)
        << tolerance;
  EXPECT_NE(message([&] {
              fit_to_tolerance({0.0, kDt, with_nan}, 0.1);
            }).find("values[1]"),
            std::string::npos);
  const std::vector<double> one = {1.0};
  EXPECT_NE(message([&] {
              fit_to_tolerance({0.0, kDt, one}, 0.1);
            }).find("at least 2"),
            std::string::npos);

  ChannelGrid ragged{0.0, kDt, {good, short_channel}};
  const std::vector<double> two = {0.1, 0.1};
  EXPECT_NE(message([&] { fit_to_tolerances(ragged, two); }).find("grid.channels[1]"),
            std::string::npos);
  ChannelGrid grid{0.0, kDt, {good, good}};
  const std::vector<double> bad_tolerance = {0.1, NAN};
  EXPECT_NE(message([&] { fit_to_tolerances(grid, bad_tolerance); }).find("tolerances[1]"),
            std::string::npos);
  EXPECT_NE(message([&] { fit_to_tolerances(grid, std::vector<double>{0.1}); }).find("tolerances"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit_to_tolerances(ChannelGrid{}, std::vector<double>{});
            }).find("grid.channels"),
            std::string::npos);
  const DemandFn nan_demand = [](std::span<const CubicBSpline>, RefineDemand& demand) {
    demand.at(1, 7) = NAN;
  };
  EXPECT_NE(message([&] { refine(grid, nan_demand); }).find("channel 1, frame 7"),
            std::string::npos);
  EXPECT_NE(message([&] { refine(grid, DemandFn{}); }).find("demand_fn"), std::string::npos);
  EXPECT_NE(message([&] {
              blame_weighted_residuals(grid, [](auto, auto) {}, 0.1, {1.0});
            }).find("channel_weights"),
            std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
