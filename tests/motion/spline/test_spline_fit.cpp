#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/spline_fit.hpp"
#include "spline_test_signals.hpp"

namespace mocap::motion {
namespace {

using test::sample;

double cubic(double t) { return 2.0 - 3.0 * t + 0.5 * t * t - 0.75 * t * t * t; }
double cubic_first(double t) { return -3.0 + t - 2.25 * t * t; }
double cubic_second(double t) { return 1.0 - 4.5 * t; }

std::string invalid_argument_message(auto&& call) {
  try {
    call();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "no std::invalid_argument";
}

TEST(SplineFit, ReproducesPolynomialsUpToCubicWithUniformKnots) {
  const double dt = 1.0 / 120.0;
  const std::vector<double (*)(double)> polynomials = {
      [](double) { return 3.5; }, [](double t) { return 1.0 - 2.0 * t; },
      [](double t) { return 0.3 + t - 4.0 * t * t; }, cubic};
  for (std::size_t degree = 0; degree < polynomials.size(); ++degree) {
    const std::vector<double> values = sample(361, -0.5, dt, polynomials[degree]);
    const UniformSamples samples{-0.5, dt, values};
    for (const std::size_t control_points : {4u, 7u, 40u, 200u}) {
      const CubicBSpline spline = fit_uniform(samples, control_points);
      for (double t = samples.t0; t <= samples.t1(); t += 0.0137)
        EXPECT_NEAR(spline.value(t), polynomials[degree](t), 1e-9)
            << "degree " << degree << ", " << control_points << " control points, t = " << t;
    }
  }
}

TEST(SplineFit, ReproducesCubicDerivativesWithNonUniformKnots) {
  const double dt = 0.01;
  const std::vector<double> values = sample(301, 0.0, dt, cubic);
  const UniformSamples samples{0.0, dt, values};
  const std::vector<double> interior = {0.05, 0.07, 0.5, 1.2, 1.25, 2.0, 2.9};
  const CubicBSpline spline = fit_with_knots(samples, interior);
  EXPECT_FALSE(spline.has_uniform_knots());
  for (double t = 0.0; t <= 3.0; t += 0.0093) {
    const SplineSample s = spline.evaluate(t);
    EXPECT_NEAR(s.value, cubic(t), 1e-9) << t;
    EXPECT_NEAR(s.first, cubic_first(t), 1e-7) << t;
    EXPECT_NEAR(s.second, cubic_second(t), 1e-5) << t;
  }
}

TEST(SplineFit, ErrorDecreasesAsControlPointsIncrease) {
  const double dt = 1.0 / 120.0;
  const std::vector<double> values = test::mocap_like_channel(1200, dt, 3, 0.0);
  const UniformSamples samples{0.0, dt, values};
  // Doubling the span count nests the spline spaces, so the least-squares (RMS) error cannot
  // grow; for a smooth signal it falls like h^4, and the max error with it.
  double previous_rms = INFINITY;
  double previous_max = INFINITY;
  for (const std::size_t spans : {8u, 16u, 32u, 64u, 128u, 256u}) {
    const CubicBSpline spline = fit_uniform(samples, spans + 3);
    double squares = 0.0;
    for (std::size_t i = 0; i < values.size(); ++i)
      squares += std::pow(spline.value(samples.time(i)) - values[i], 2);
    const double rms = std::sqrt(squares / static_cast<double>(values.size()));
    const double max = max_abs_error(spline, samples);
    EXPECT_LT(rms, previous_rms) << spans << " spans";
    if (spans >= 32) {  // pre-asymptotic max errors of very coarse fits may wobble
      EXPECT_LT(max, previous_max) << spans << " spans";
    }
    if (spans >= 64) {
      EXPECT_LT(max, previous_max / 8) << spans << " spans";  // ~h^4 regime
    }
    previous_rms = rms;
    previous_max = max;
  }
  EXPECT_LT(previous_max, 1e-3);  // on a signal of amplitude ~30
}

TEST(SplineFit, InterpolateIsExactForAnySampleCount) {
  for (const std::size_t count : {2u, 3u, 4u, 5u, 17u, 500u}) {
    const std::vector<double> values = test::mocap_like_channel(count, 0.01, 11, 1.0);
    const UniformSamples samples{1.0, 0.01, values};
    const CubicBSpline spline = interpolate(samples);
    EXPECT_EQ(spline.control_point_count(), std::max<std::size_t>(4, count));
    EXPECT_LT(max_abs_error(spline, samples), 1e-9) << count << " samples";
  }
}

TEST(SplineFit, SmoothingKeepsSparseFitsWellPosed) {
  // Knots crowded between two samples leave spans without data: only the penalty pins those
  // control points. It is zero on cubics, so a cubic is still reproduced.
  const std::vector<double> values = sample(40, 0.0, 1.0, [](double t) { return cubic(t / 39); });
  const UniformSamples samples{0.0, 1.0, values};
  const std::vector<double> interior = {10.1, 10.2, 10.3, 10.4, 10.5, 10.6, 20.0};
  const CubicBSpline spline = fit_with_knots(samples, interior);
  for (double t = 0.0; t <= 39.0; t += 0.05) EXPECT_NEAR(spline.value(t), cubic(t / 39), 1e-9);
  // Without it the same problem is singular, reported as such rather than garbage.
  EXPECT_THROW(fit_with_knots(samples, interior, FitOptions{0.0}), std::runtime_error);
}

TEST(SplineFit, TwoOrThreeSamplesGiveTheLowestDegreeInterpolant) {
  const std::vector<double> two = {1.0, 3.0};
  const CubicBSpline line = fit_uniform({0.0, 1.0, two}, 4);
  EXPECT_NEAR(line.value(0.25), 1.5, 1e-15);
  EXPECT_NEAR(line.evaluate(0.7).second, 0.0, 1e-12);
  const std::vector<double> three = {1.0, 0.0, 1.0};
  const CubicBSpline parabola = fit_uniform({-1.0, 1.0, three}, 4);
  EXPECT_NEAR(parabola.value(0.5), 0.25, 1e-15);
  EXPECT_NEAR(parabola.evaluate(0.3).second, 2.0, 1e-12);
}

TEST(SplineFit, RejectsBadInputNamingTheParameter) {
  const std::vector<double> one = {1.0};
  const std::vector<double> good = {1.0, 2.0, 3.0, 4.0, 5.0};
  const std::vector<double> with_nan = {1.0, 2.0, NAN, 4.0};
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({0.0, 1.0, one}, 4);
            }).find("samples.values: need at least 2"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({0.0, 1.0, with_nan}, 4);
            }).find("samples.values[2]"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({0.0, 0.0, good}, 4);
            }).find("samples.dt"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({INFINITY, 1.0, good}, 4);
            }).find("samples.t0"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({0.0, 1.0, good}, 3);
            }).find("control_points"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({0.0, 1.0, good}, 6);
            }).find("control_points"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              fit_uniform({0.0, 1.0, good}, 4, FitOptions{-1.0});
            }).find("options.smoothing"),
            std::string::npos);
  const std::vector<double> outside = {5.0};
  EXPECT_NE(invalid_argument_message([&] {
              fit_with_knots({0.0, 1.0, good}, outside);
            }).find("interior_knots"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              interpolate({0.0, 1.0, with_nan});
            }).find("samples.values[2]"),
            std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
