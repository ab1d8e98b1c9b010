#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/bspline.hpp"

namespace mocap::motion {
namespace {

CubicBSpline wavy_uniform() {
  return CubicBSpline::uniform(-1.0, 3.0, {0.5, -2.0, 1.0, 4.0, 3.0, -1.0, 0.0, 2.5});
}

CubicBSpline wavy_non_uniform() {
  const std::vector<double> interior = {-0.7, -0.6, 0.4, 1.9, 2.0, 2.95};
  return CubicBSpline::with_interior_knots(-1.0, 3.0, interior,
                                           {0.5, -2.0, 1.0, 4.0, 3.0, -1.0, 0.0, 2.5, 1.0, -3.0});
}

TEST(CubicBSpline, ClampedEndsInterpolateEndControlPoints) {
  for (const CubicBSpline& spline : {wavy_uniform(), wavy_non_uniform()}) {
    EXPECT_DOUBLE_EQ(spline.value(spline.t0()), spline.control_points().front());
    EXPECT_DOUBLE_EQ(spline.value(spline.t1()), spline.control_points().back());
    EXPECT_EQ(spline.knots().size(), spline.control_point_count() + 4);
  }
}

TEST(CubicBSpline, UniformKnotsAreDetected) {
  EXPECT_TRUE(wavy_uniform().has_uniform_knots());
  EXPECT_FALSE(wavy_non_uniform().has_uniform_knots());
  const std::vector<double> interior = {1.0, 2.0, 3.0};
  EXPECT_TRUE(CubicBSpline::with_interior_knots(0.0, 4.0, interior, {1, 2, 3, 4, 5, 6, 7})
                  .has_uniform_knots());
}

TEST(CubicBSpline, SpanIndexMatchesBruteForceSearch) {
  std::mt19937 rng(7);
  for (const CubicBSpline& spline : {wavy_uniform(), wavy_non_uniform()}) {
    std::uniform_real_distribution<double> time(spline.t0(), spline.t1());
    const auto knots = spline.knots();
    for (int trial = 0; trial < 2000; ++trial) {
      const double t = time(rng);
      const std::size_t s = spline.span_index(t);
      ASSERT_GE(s, 3u);
      ASSERT_LE(s, spline.control_point_count() - 1);
      EXPECT_LE(knots[s], t + 1e-12);
      EXPECT_LE(t, knots[s + 1] + 1e-12);
    }
  }
}

TEST(CubicBSpline, BasisIsAPartitionOfUnity) {
  const CubicBSpline spline = wavy_non_uniform();
  for (double t = spline.t0(); t <= spline.t1(); t += 0.013) {
    double basis[4];
    CubicBSpline::basis_values(spline.knots(), spline.span_index(t), t, basis);
    double sum = 0.0;
    for (const double b : basis) {
      EXPECT_GE(b, -1e-15);
      sum += b;
    }
    EXPECT_NEAR(sum, 1.0, 1e-14);
  }
}

TEST(CubicBSpline, DerivativesMatchFiniteDifferences) {
  const double h = 1e-5;
  for (const CubicBSpline& spline : {wavy_uniform(), wavy_non_uniform()}) {
    for (double t = spline.t0() + 0.01; t < spline.t1() - 0.01; t += 0.0371) {
      const SplineSample at = spline.evaluate(t);
      const SplineSample ahead = spline.evaluate(t + h);
      const SplineSample behind = spline.evaluate(t - h);
      EXPECT_NEAR(at.first, (ahead.value - behind.value) / (2 * h), 1e-5) << "t = " << t;
      EXPECT_NEAR(at.second, (ahead.first - behind.first) / (2 * h), 1e-4) << "t = " << t;
    }
  }
}

TEST(CubicBSpline, IsC2AcrossInteriorKnots) {
  const CubicBSpline spline = wavy_non_uniform();
  const double eps = 1e-12;
  for (const double knot : spline.interior_knots()) {
    const SplineSample before = spline.evaluate(knot - eps);
    const SplineSample after = spline.evaluate(knot + eps);
    EXPECT_NEAR(before.value, after.value, 1e-6);
    EXPECT_NEAR(before.first, after.first, 1e-5);
    EXPECT_NEAR(before.second, after.second, 1e-5);  // only the third derivative jumps
  }
}

TEST(CubicBSpline, HoldsEndValuesOutsideDomainAndPropagatesNaN) {
  const CubicBSpline spline = wavy_uniform();
  const SplineSample before = spline.evaluate(-5.0);
  EXPECT_EQ(before.value, spline.control_points().front());
  EXPECT_EQ(before.first, 0.0);
  const SplineSample after = spline.evaluate(1e9);
  EXPECT_EQ(after.value, spline.control_points().back());
  EXPECT_EQ(after.second, 0.0);
  EXPECT_TRUE(std::isnan(spline.evaluate(std::nan("")).value));
  EXPECT_TRUE(std::isnan(spline.evaluate(std::nan("")).first));
  // Infinite times are outside the domain, not a crash.
  EXPECT_EQ(spline.value(INFINITY), spline.control_points().back());
  EXPECT_EQ(spline.value(-INFINITY), spline.control_points().front());
}

TEST(CubicBSpline, ConstantControlPointsGiveAConstant) {
  const CubicBSpline spline = CubicBSpline::uniform(0.0, 1.0, std::vector<double>(9, 4.25));
  for (double t = 0.0; t <= 1.0; t += 0.01) {
    const SplineSample s = spline.evaluate(t);
    EXPECT_NEAR(s.value, 4.25, 1e-14);
    EXPECT_NEAR(s.first, 0.0, 1e-12);
    EXPECT_NEAR(s.second, 0.0, 1e-10);
  }
}

TEST(CubicBSpline, RejectsBadConstruction) {
  const auto message_of = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "no exception";
  };
  EXPECT_NE(message_of([] {
              CubicBSpline::uniform(0.0, 1.0, {1, 2, 3});
            }).find("control_points"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              CubicBSpline::uniform(1.0, 1.0, {1, 2, 3, 4});
            }).find("t1"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              CubicBSpline::uniform(NAN, 1.0, {1, 2, 3, 4});
            }).find("t0"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              CubicBSpline::uniform(0.0, 1.0, {1, 2, NAN, 4});
            }).find("control_points[2]"),
            std::string::npos);
  const std::vector<double> unsorted = {0.5, 0.4};
  EXPECT_NE(message_of([&] {
              CubicBSpline::with_interior_knots(0.0, 1.0, unsorted, {1, 2, 3, 4, 5, 6});
            }).find("interior_knots[1]"),
            std::string::npos);
  const std::vector<double> outside = {0.5, 1.0};
  EXPECT_NE(message_of([&] {
              CubicBSpline::with_interior_knots(0.0, 1.0, outside, {1, 2, 3, 4, 5, 6});
            }).find("interior_knots"),
            std::string::npos);
  const std::vector<double> one = {0.5};
  EXPECT_NE(message_of([&] {
              CubicBSpline::with_interior_knots(0.0, 1.0, one, {1, 2, 3, 4});
            }).find("control_points"),
            std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
