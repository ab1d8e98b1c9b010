#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/periodic_fit.hpp"
#include "spline_test_signals.hpp"

namespace mocap::motion {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::vector<double> random_control_points(std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> value(-10.0, 10.0);
  std::vector<double> points(count);
  for (double& p : points) p = value(rng);
  return points;
}

// A gait-like cycle that does not close: a little drift and a slope change at the end.
std::vector<double> open_cycle(std::size_t count, double dt, double period) {
  return test::sample(count, 0.0, dt, [&](double t) {
    return 10.0 * std::sin(kTwoPi * t / period) + 3.0 * std::cos(2.0 * kTwoPi * t / period) +
           2.5 * t / period + 1.5 * std::sin(0.9 * kTwoPi * t / period);
  });
}

void expect_seam_is_c2(const PeriodicCubicBSpline& spline) {
  const double start = spline.t0();
  const double end = spline.t0() + spline.period();
  const SplineSample at_start = spline.evaluate(start);
  const SplineSample at_end = spline.evaluate(end);
  EXPECT_NEAR(at_end.value - spline.drift_per_period(), at_start.value, 1e-9);
  EXPECT_NEAR(at_end.first, at_start.first, 1e-9);
  EXPECT_NEAR(at_end.second, at_start.second, 1e-9);
  // One-sided: central differences straddling the seam agree with the derivatives there, which
  // fails if value, slope or curvature jumps at the seam.
  const double h = 1e-6;
  const SplineSample before = spline.evaluate(end - h);
  const SplineSample after = spline.evaluate(end + h);
  const double slope_scale = 1.0 + std::abs(at_start.first);
  const double curvature_scale = 1.0 + std::abs(at_start.second);
  EXPECT_NEAR((after.value - before.value) / (2 * h), at_end.first, 1e-5 * slope_scale);
  EXPECT_NEAR((after.first - before.first) / (2 * h), at_end.second, 1e-4 * curvature_scale);
  EXPECT_NEAR(after.second, before.second, 1e-3 * curvature_scale);
}

TEST(PeriodicBSpline, EvaluationWrapsAndDerivativesMatchFiniteDifferences) {
  const PeriodicCubicBSpline spline(0.25, 1.5, random_control_points(9, 1));
  const double h = 1e-5;
  for (double t = -3.0; t < 5.0; t += 0.0917) {
    const SplineSample s = spline.evaluate(t);
    const SplineSample shifted = spline.evaluate(t + 3 * spline.period());
    EXPECT_NEAR(s.value, shifted.value, 1e-9);
    EXPECT_NEAR(s.first, shifted.first, 1e-8);
    const SplineSample ahead = spline.evaluate(t + h);
    const SplineSample behind = spline.evaluate(t - h);
    EXPECT_NEAR(s.first, (ahead.value - behind.value) / (2 * h), 1e-4) << t;
    EXPECT_NEAR(s.second, (ahead.first - behind.first) / (2 * h), 1e-3) << t;
  }
  // Times so far out that the wrap loses all precision still give a finite value.
  EXPECT_TRUE(std::isfinite(spline.value(1e300)));
  EXPECT_TRUE(std::isfinite(spline.value(-1e300)));
  EXPECT_TRUE(std::isnan(spline.value(NAN)));
  EXPECT_TRUE(std::isnan(spline.value(INFINITY)));
}

TEST(PeriodicBSpline, TimesBeyondAnyPrecisionStayWithinTheControlPoints) {
  // A loop QUERY at t = 1e300 once converted a phase of ~1e285 to size_t (undefined behaviour,
  // found by the session fuzzer). Such times evaluate somewhere on the curve, never outside it.
  const std::vector<double> control = random_control_points(9, 4);
  const PeriodicCubicBSpline spline(0.25, 1.5, control);
  const double lowest = *std::min_element(control.begin(), control.end());
  const double highest = *std::max_element(control.begin(), control.end());
  for (const double t : {1e300, -1e300, 1.7e308, -1.7e308, 3.0e19, -7.5e22}) {
    const double value = spline.evaluate(t).value;
    EXPECT_TRUE(std::isfinite(value)) << t;
    EXPECT_GE(value, lowest) << t;
    EXPECT_LE(value, highest) << t;
  }
}

TEST(PeriodicFit, ReproducesAPeriodicSpline) {
  const PeriodicCubicBSpline truth(0.3, 1.1, random_control_points(12, 2));
  const double dt = 1.1 / 110.0;
  const std::vector<double> values =
      test::sample(275, 0.3, dt, [&](double t) { return truth.value(t); });  // 2.5 periods
  // Exact without the penalty; the default penalty biases by far less than any mocap noise.
  const PeriodicCubicBSpline fit = fit_periodic({0.3, dt, values}, 1.1, 12, FitOptions{0.0});
  const PeriodicCubicBSpline smoothed = fit_periodic({0.3, dt, values}, 1.1, 12);
  for (double t = 0.0; t < 3.0; t += 0.0123) {
    EXPECT_NEAR(fit.value(t), truth.value(t), 1e-9) << t;
    EXPECT_NEAR(smoothed.value(t), truth.value(t), 1e-6) << t;
  }
  EXPECT_EQ(fit.drift_rate(), 0.0);
  expect_seam_is_c2(fit);
}

TEST(PeriodicFit, ReproducesPeriodicPlusLinearDrift) {
  const PeriodicCubicBSpline truth(0.0, 0.8, random_control_points(10, 3), -2.75);
  const double dt = 1.0 / 120.0;
  const std::vector<double> values =
      test::sample(97, 0.0, dt, [&](double t) { return truth.value(t); });  // frames 0..96 = 0.8 s
  const PeriodicCubicBSpline fit =
      fit_periodic_with_drift({0.0, dt, values}, 0.8, 10, FitOptions{0.0});
  const PeriodicCubicBSpline smoothed = fit_periodic_with_drift({0.0, dt, values}, 0.8, 10);
  EXPECT_NEAR(fit.drift_rate(), -2.75, 1e-9);
  EXPECT_NEAR(smoothed.drift_rate(), -2.75, 1e-6);
  for (double t = -1.0; t < 3.0; t += 0.0173) {
    EXPECT_NEAR(fit.value(t), truth.value(t), 1e-9) << t;
    EXPECT_NEAR(smoothed.value(t), truth.value(t), 1e-6) << t;
  }
  // Travel accumulates: two cycles later the value is 2 * drift further.
  EXPECT_NEAR(fit.value(0.1 + 1.6) - fit.value(0.1), 2 * fit.drift_per_period(), 1e-9);
  expect_seam_is_c2(fit);
}

TEST(PeriodicFit, SeamIsC2EvenWhenTheDataDoesNotClose) {
  const double dt = 1.0 / 120.0;
  const double period = 1.0;
  const std::vector<double> values = open_cycle(121, dt, period);
  expect_seam_is_c2(fit_periodic({0.0, dt, values}, period, 24));
  expect_seam_is_c2(fit_periodic_with_drift({0.0, dt, values}, period, 24));
  expect_seam_is_c2(fit_periodic({0.0, dt, values}, period, 5));
}

TEST(PeriodicFit, DriftFitAbsorbsTravelThatAPurePeriodicFitCannot) {
  const double dt = 1.0 / 120.0;
  const double period = 1.0;
  // Root travel: steady speed plus a per-step surge.
  const std::vector<double> values = test::sample(
      121, 0.0, dt, [&](double t) { return 40.0 * t + 1.5 * std::sin(2.0 * kTwoPi * t / period); });
  const UniformSamples samples{0.0, dt, values};
  const PeriodicCubicBSpline drift = fit_periodic_with_drift(samples, period, 20);
  EXPECT_NEAR(drift.drift_per_period(), 40.0, 1e-3);
  EXPECT_LT(max_abs_error(drift, samples), 1e-3);
  EXPECT_GT(max_abs_error(fit_periodic(samples, period, 20), samples), 5.0);
}

TEST(SeamSpread, ClosesTheCycleSmoothly) {
  const double dt = 1.0 / 120.0;
  const double period = 1.0;
  const std::vector<double> raw = open_cycle(121, dt, period);
  const std::vector<double> spread = spread_seam_mismatch(raw);
  ASSERT_EQ(spread.size(), raw.size());
  EXPECT_EQ(spread.back(), spread.front());
  EXPECT_EQ(spread.front(), raw.front());  // the start is untouched
  // A kink shows as an outlier second difference at the seam of the periodic extension
  // (index 120 is index 0). With slopes matched it is no worse than its neighbours'.
  const auto seam_kink = [](const std::vector<double>& v) {
    const double at_seam = v[119] - 2 * v[120] + v[1];
    const double neighbours = 0.5 * ((v[118] - 2 * v[119] + v[120]) + (v[0] - 2 * v[1] + v[2]));
    return std::abs(at_seam - neighbours);
  };
  SeamSpreadOptions values_only;
  values_only.slope_window = 0;
  const double kink_values_only = seam_kink(spread_seam_mismatch(raw, values_only));
  const double kink = seam_kink(spread);
  EXPECT_LT(kink, 0.25 * kink_values_only) << kink << " vs " << kink_values_only;
  // The correction is smooth: its second differences stay tiny next to the signal's.
  double correction_bend = 0.0;
  for (std::size_t i = 1; i + 1 < raw.size(); ++i) {
    const double c0 = raw[i - 1] - spread[i - 1];
    const double c1 = raw[i] - spread[i];
    const double c2 = raw[i + 1] - spread[i + 1];
    correction_bend = std::max(correction_bend, std::abs(c0 - 2 * c1 + c2));
  }
  EXPECT_LT(correction_bend, 0.01);
  // A periodic fit of the spread window follows it closely, seam included; the raw window
  // cannot be followed there.
  const UniformSamples spread_samples{0.0, dt, spread};
  const UniformSamples raw_samples{0.0, dt, raw};
  EXPECT_LT(max_abs_error(fit_periodic(spread_samples, period, 30), spread_samples), 0.05);
  EXPECT_GT(max_abs_error(fit_periodic(raw_samples, period, 30), raw_samples), 0.5);
}

TEST(SeamSpread, ValuesOnlyModeLeavesSlopes) {
  const std::vector<double> window = {0.0, 1.0, 2.0, 3.0, 4.0};
  SeamSpreadOptions options;
  options.slope_window = 0;
  const std::vector<double> spread = spread_seam_mismatch(window, options);
  EXPECT_EQ(spread.front(), 0.0);
  EXPECT_EQ(spread.back(), 0.0);
  EXPECT_NEAR(spread[2], 2.0 - 4.0 * 0.5, 1e-12);  // smoothstep(1/2) = 1/2
}

TEST(PeriodicFit, ToleranceDriverMeetsTheBound) {
  const double dt = 1.0 / 120.0;
  std::vector<double> values = open_cycle(241, dt, 2.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  for (double& v : values) v += noise(rng);
  const std::vector<double> closed = spread_seam_mismatch(values);
  const UniformSamples samples{0.0, dt, closed};
  for (const double tolerance : {0.5, 0.1}) {
    const PeriodicToleranceFit fit = fit_periodic_to_tolerance(samples, 2.0, tolerance, false);
    EXPECT_LE(fit.max_error, tolerance);
    EXPECT_DOUBLE_EQ(fit.max_error, max_abs_error(fit.spline, samples));
  }
  // Below the noise: ends at one control point per phase, which interpolates.
  const PeriodicToleranceFit exact = fit_periodic_to_tolerance(samples, 2.0, 1e-9, false);
  EXPECT_EQ(exact.spline.control_point_count(), 240u);
  EXPECT_LT(exact.max_error, 1e-9);
}

TEST(PeriodicFit, RejectsBadInputNamingTheParameter) {
  const std::vector<double> good = test::sample(50, 0.0, 0.01, [](double t) { return t; });
  const std::vector<double> with_nan = {1.0, 2.0, NAN};
  const std::vector<double> one = {1.0};
  const auto message = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "no std::invalid_argument";
  };
  EXPECT_NE(message([&] {
              fit_periodic({0.0, 0.01, good}, 0.0, 8);
            }).find("period"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit_periodic({0.0, 0.01, good}, NAN, 8);
            }).find("period"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit_periodic({0.0, 0.01, good}, 0.5, 3);
            }).find("control_points"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit_periodic_with_drift({0.0, 0.01, with_nan}, 0.5, 8);
            }).find("samples.values[2]"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit_periodic({0.0, 0.01, one}, 0.5, 8);
            }).find("at least 2"),
            std::string::npos);
  EXPECT_NE(message([&] {
              fit_periodic_to_tolerance({0.0, 0.01, good}, 0.5, 0.0, false);
            }).find("tolerance"),
            std::string::npos);
  EXPECT_NE(message([&] { spread_seam_mismatch(one); }).find("window"), std::string::npos);
  EXPECT_NE(message([&] { spread_seam_mismatch(with_nan); }).find("window[2]"), std::string::npos);
  EXPECT_NE(message([&] {
              spread_seam_mismatch(good, SeamSpreadOptions{40});
            }).find("options.slope_window"),
            std::string::npos);
  EXPECT_NE(message([&] {
              PeriodicCubicBSpline(0.0, -1.0, {1, 2, 3, 4});
            }).find("period"),
            std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
