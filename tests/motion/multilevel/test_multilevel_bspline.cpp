// The 1-D multilevel B-spline core: fitting, band-limited evaluation, band edits.
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/multilevel_bspline.hpp"
#include "multilevel_test_support.hpp"

namespace mocap::motion {
namespace {

using mocap::test::expect_invalid_argument;

std::vector<double> sampled(std::size_t n, double dt, auto&& f) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = f(dt * static_cast<double>(i));
  return v;
}

TEST(MultilevelBSpline, CubicIsExactAtLevelZero) {
  const auto cubic = [](double t) { return 0.3 - 1.2 * t + 0.7 * t * t - 0.25 * t * t * t; };
  const std::vector<double> y = sampled(241, 1.0 / 120.0, cubic);
  const UniformSamples samples{0.0, 1.0 / 120.0, y};
  const MultilevelBSpline s = fit_multilevel(samples, {.tolerance = 1e-9});
  ASSERT_EQ(s.level_count(), 1u);
  EXPECT_EQ(s.control_point_count(), 4u);
  for (double t = 0.0; t <= 2.0; t += 0.013) EXPECT_NEAR(s.value(t), cubic(t), 1e-9) << t;
}

TEST(MultilevelBSpline, LevelsHalveTheSpacingAndResidualShrinks) {
  const std::vector<double> y = mocap::test::synthetic_channel("lfemur", 0, 4.0);
  const UniformSamples samples{0.0, 1.0 / 120.0, y};
  MultilevelBSpline s;
  // Nested spaces (halved spacing) and least squares per level: the RMS residual can only
  // fall; the max residual falls overall (not necessarily at every single level).
  const auto rms = [&] {
    double sum = 0.0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double r = s.value(samples.time(i)) - y[i];
      sum += r * r;
    }
    return std::sqrt(sum / static_cast<double>(y.size()));
  };
  double previous = 1e300;
  double first_max = 0.0;
  for (std::size_t k = 0; k < 7; ++k) {
    ASSERT_TRUE(s.add_residual_level(samples, multilevel_control_points(4, k)));
    EXPECT_EQ(s.level(k).control_point_count(), (1u << k) + 3u);
    const double err = rms();
    EXPECT_LT(err, previous) << "level " << k;
    previous = err;
    if (k == 0) first_max = max_abs_error(s, samples);
  }
  EXPECT_LT(max_abs_error(s, samples), 0.05 * first_max);
  // The 1-D fit stops as soon as the tolerance holds and never adds a needless level.
  const MultilevelBSpline fitted = fit_multilevel(samples, {.tolerance = 0.05});
  EXPECT_LE(max_abs_error(fitted, samples), 0.05);
  ASSERT_GE(fitted.level_count(), 2u);
  MultilevelBSpline fewer(
      std::vector<CubicBSpline>(fitted.levels().begin(), fitted.levels().end() - 1));
  EXPECT_GT(max_abs_error(fewer, samples), 0.05);
}

TEST(MultilevelBSpline, StopsWhenLevelsWouldOutnumberSamples) {
  const std::vector<double> y = sampled(40, 0.01, [](double t) { return std::sin(40.0 * t); });
  const MultilevelBSpline s = fit_multilevel({0.0, 0.01, y}, {.tolerance = 1e-12});
  ASSERT_GE(s.level_count(), 1u);
  EXPECT_LE(s.level(s.level_count() - 1).control_point_count(), 40u);
  EXPECT_GT(multilevel_control_points(4, s.level_count()), 40u);
}

TEST(MultilevelBSpline, WeightsSelectBands) {
  const std::vector<double> y = mocap::test::synthetic_channel("rtibia", 0, 3.0);
  const UniformSamples samples{0.0, 1.0 / 120.0, y};
  const MultilevelBSpline s = fit_multilevel(samples, {.tolerance = 1e-3, .max_levels = 8});
  ASSERT_GE(s.level_count(), 3u);
  const std::vector<double> low = {1.0, 1.0};
  const std::vector<double> high = {0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  const std::vector<double> all(s.level_count(), 1.0);
  const std::vector<double> half_detail = {1.0, 1.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  for (double t = 0.0; t <= 3.0; t += 0.037) {
    const double l = s.level(0).value(t) + s.level(1).value(t);
    EXPECT_NEAR(s.value(t, low), l, 1e-12);
    EXPECT_NEAR(s.value(t, low) + s.value(t, high), s.value(t), 1e-9);
    EXPECT_NEAR(s.value(t, all), s.value(t), 1e-12);
    EXPECT_NEAR(s.value(t, half_detail), l + 0.5 * (s.value(t) - l), 1e-9);
    EXPECT_EQ(s.value(t, std::vector<double>{}), 0.0);
    const SplineSample e = s.evaluate(t, low);
    EXPECT_NEAR(e.value, l, 1e-12);
    EXPECT_NEAR(e.first, s.level(0).evaluate(t).first + s.level(1).evaluate(t).first, 1e-9);
  }
  // The low band is smoother than the whole: much smaller second derivative.
  double low_curv = 0.0, all_curv = 0.0;
  for (double t = 0.0; t <= 3.0; t += 0.01) {
    low_curv = std::max(low_curv, std::abs(s.evaluate(t, low).second));
    all_curv = std::max(all_curv, std::abs(s.evaluate(t).second));
  }
  EXPECT_LT(low_curv, 0.5 * all_curv);
}

TEST(MultilevelBSpline, OffsetAndScaleLowBandKeepDetail) {
  const std::vector<double> y = mocap::test::synthetic_channel("lhumerus", 1, 2.0);
  const MultilevelBSpline s = fit_multilevel({0.0, 1.0 / 120.0, y}, {.tolerance = 1e-3});
  ASSERT_GE(s.level_count(), 3u);
  const MultilevelBSpline shifted = offset_low_band(s, 15.0);
  const MultilevelBSpline scaled = scale_low_band(s, 2, 0.5, 10.0);
  const std::vector<double> high(s.level_count(), 1.0);
  std::vector<double> only_high = high;
  only_high[0] = only_high[1] = 0.0;
  for (double t = 0.0; t <= 2.0; t += 0.05) {
    EXPECT_NEAR(shifted.value(t), s.value(t) + 15.0, 1e-9);
    const double low = s.level(0).value(t) + s.level(1).value(t);
    EXPECT_NEAR(scaled.value(t), 10.0 + 0.5 * (low - 10.0) + s.value(t, only_high), 1e-9);
    EXPECT_NEAR(scaled.value(t, only_high), s.value(t, only_high), 1e-12);
  }
}

TEST(MultilevelBSpline, TransplantNormalisesTime) {
  const std::vector<double> a = mocap::test::synthetic_channel("lfemur", 0, 2.0);
  const std::vector<double> b = mocap::test::synthetic_channel("rfemur", 0, 3.0);
  const MultilevelBSpline sa = fit_multilevel({0.0, 1.0 / 120.0, a}, {.tolerance = 1e-3});
  const MultilevelBSpline sb = fit_multilevel({0.5, 1.0 / 120.0, b}, {.tolerance = 1e-3});
  ASSERT_GE(sa.level_count(), 2u);
  ASSERT_GE(sb.level_count(), 3u);
  const MultilevelBSpline mixed = transplant_high_bands(sa, sb, 2);
  ASSERT_EQ(mixed.level_count(), sb.level_count());
  EXPECT_DOUBLE_EQ(mixed.t0(), sa.t0());
  EXPECT_DOUBLE_EQ(mixed.t1(), sa.t1());
  const double ta = sa.t1() - sa.t0(), tb = sb.t1() - sb.t0();
  for (double u = 0.0; u <= 1.0; u += 0.01) {
    const double t = sa.t0() + u * ta;
    double expected = sa.level(0).value(t) + sa.level(1).value(t);
    for (std::size_t k = 2; k < sb.level_count(); ++k)
      expected += sb.level(k).value(sb.t0() + u * tb);
    EXPECT_NEAR(mixed.value(t), expected, 1e-9) << u;
  }
}

TEST(MultilevelBSpline, BadOptionsNameTheField) {
  const std::vector<double> y(50, 1.0);
  const UniformSamples samples{0.0, 0.01, y};
  expect_invalid_argument([&] { fit_multilevel(samples, {.tolerance = 0.0}); },
                          "options.tolerance");
  expect_invalid_argument([&] { fit_multilevel(samples, {.tolerance = NAN}); },
                          "options.tolerance");
  expect_invalid_argument(
      [&] { fit_multilevel(samples, {.tolerance = 0.1, .coarse_control_points = 3}); },
      "options.coarse_control_points");
  expect_invalid_argument(
      [&] { fit_multilevel(samples, {.tolerance = 0.1, .coarse_control_points = 51}); },
      "options.coarse_control_points");
  expect_invalid_argument([&] { fit_multilevel(samples, {.tolerance = 0.1, .max_levels = 0}); },
                          "options.max_levels");
  expect_invalid_argument(
      [&] { fit_multilevel(samples, {.tolerance = 0.1, .fit = {.smoothing = -1.0}}); },
      "smoothing");
  std::vector<double> bad = y;
  bad[7] = INFINITY;
  expect_invalid_argument(
      [&] {
        fit_multilevel({0.0, 0.01, bad}, {.tolerance = 0.1});
      },
      "samples.values[7]");
  const MultilevelBSpline s = fit_multilevel(samples, {.tolerance = 0.1});
  expect_invalid_argument([&] { scale_low_band(s, 0, 2.0); }, "split");
  expect_invalid_argument([&] { scale_low_band(s, 2, 2.0); }, "split");
  expect_invalid_argument([&] { offset_low_band(s, NAN); }, "offset");
  expect_invalid_argument([&] { offset_low_band(MultilevelBSpline{}, 1.0); }, "no levels");
  EXPECT_THROW(s.level(5), std::out_of_range);
  const CubicBSpline other = CubicBSpline::uniform(0.0, 2.0, {0, 0, 0, 0});
  expect_invalid_argument([&] { MultilevelBSpline({s.level(0), other}); }, "levels[1]");
}

}  // namespace
}  // namespace mocap::motion
