#include "mocap/motion/bspline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "spline_checks.hpp"

namespace mocap::motion {

namespace {

using spline_checks::require_all_finite;
using spline_checks::require_finite;

void require_domain(double t0, double t1) {
  require_finite(t0, "t0");
  require_finite(t1, "t1");
  if (!(t1 > t0))
    throw std::invalid_argument("t1 must be greater than t0 (t0 = " + std::to_string(t0) +
                                ", t1 = " + std::to_string(t1) + ")");
}

void require_control_count(std::size_t count) {
  if (count < CubicBSpline::kMinControlPoints)
    throw std::invalid_argument("control_points: a cubic B-spline needs at least 4 (got " +
                                std::to_string(count) + ")");
}

std::vector<double> clamped_knots(double t0, double t1, std::span<const double> interior) {
  std::vector<double> knots;
  knots.reserve(interior.size() + 8);
  knots.insert(knots.end(), 4, t0);
  knots.insert(knots.end(), interior.begin(), interior.end());
  knots.insert(knots.end(), 4, t1);
  return knots;
}

// Uniform spacing to a few ulps of the domain, so fitted knot vectors built by bisection of
// uniform ones still get the O(1) lookup when they happen to be uniform.
bool is_uniform(double t0, double t1, std::span<const double> interior) {
  const double width = (t1 - t0) / static_cast<double>(interior.size() + 1);
  const double slack = 1e-12 * (std::abs(t0) + std::abs(t1) + (t1 - t0));
  for (std::size_t i = 0; i < interior.size(); ++i)
    if (std::abs(interior[i] - (t0 + width * static_cast<double>(i + 1))) > slack) return false;
  return true;
}

}  // namespace

CubicBSpline::CubicBSpline(std::vector<double> knots, std::vector<double> control, bool uniform)
    : knots_(std::move(knots)), control_(std::move(control)), uniform_(uniform) {
  if (uniform_)
    inverse_span_width_ = static_cast<double>(control_.size() - 3) / (knots_.back() - knots_[0]);
}

CubicBSpline CubicBSpline::uniform(double t0, double t1, std::vector<double> control_points) {
  require_domain(t0, t1);
  require_control_count(control_points.size());
  require_all_finite(control_points, "control_points");
  const std::size_t spans = control_points.size() - 3;
  std::vector<double> interior(spans - 1);
  const double width = (t1 - t0) / static_cast<double>(spans);
  for (std::size_t i = 0; i < interior.size(); ++i)
    interior[i] = t0 + width * static_cast<double>(i + 1);
  return CubicBSpline(clamped_knots(t0, t1, interior), std::move(control_points), true);
}

CubicBSpline CubicBSpline::with_interior_knots(double t0, double t1,
                                               std::span<const double> interior_knots,
                                               std::vector<double> control_points) {
  require_domain(t0, t1);
  require_control_count(control_points.size());
  require_all_finite(control_points, "control_points");
  require_all_finite(interior_knots, "interior_knots");
  if (control_points.size() != interior_knots.size() + 4)
    throw std::invalid_argument("control_points: need interior_knots.size() + 4 = " +
                                std::to_string(interior_knots.size() + 4) + " (got " +
                                std::to_string(control_points.size()) + ")");
  double previous = t0;
  for (std::size_t i = 0; i < interior_knots.size(); ++i) {
    if (!(interior_knots[i] > previous))
      throw std::invalid_argument("interior_knots[" + std::to_string(i) +
                                  "] must be greater than the previous knot and t0");
    previous = interior_knots[i];
  }
  if (!(previous < t1) && !interior_knots.empty())
    throw std::invalid_argument("interior_knots must all be less than t1");
  return CubicBSpline(clamped_knots(t0, t1, interior_knots), std::move(control_points),
                      is_uniform(t0, t1, interior_knots));
}

std::size_t CubicBSpline::span_index(double t) const noexcept {
  const std::size_t last_span = control_.size() - 1;
  if (!(t > knots_.front())) return 3;  // also NaN
  if (t >= knots_.back()) return last_span;
  if (uniform_) {
    const double position = (t - knots_.front()) * inverse_span_width_;
    return std::min(3 + static_cast<std::size_t>(position), last_span);
  }
  // First interior knot greater than t; the span starts one before it.
  const auto first = knots_.begin() + 4;
  const auto last = knots_.begin() + static_cast<std::ptrdiff_t>(control_.size());
  return static_cast<std::size_t>(std::upper_bound(first, last, t) - knots_.begin()) - 1;
}

void CubicBSpline::basis_values(std::span<const double> knots, std::size_t span, double t,
                                double (&out)[4]) noexcept {
  // Cox-de Boor triangle restricted to the non-zero functions (NURBS Book A2.2).
  double left[4];
  double right[4];
  out[0] = 1.0;
  for (std::size_t j = 1; j <= 3; ++j) {
    left[j] = t - knots[span + 1 - j];
    right[j] = knots[span + j] - t;
    double saved = 0.0;
    for (std::size_t r = 0; r < j; ++r) {
      const double temp = out[r] / (right[r + 1] + left[j - r]);
      out[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    out[j] = saved;
  }
}

SplineSample CubicBSpline::evaluate(double t) const noexcept {
  if (std::isnan(t)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  // Outside the domain the channel holds its end value.
  if (t < knots_.front()) return {control_.front(), 0.0, 0.0};
  if (t > knots_.back()) return {control_.back(), 0.0, 0.0};

  const std::size_t s = span_index(t);
  const double* u = knots_.data();
  const double* c = control_.data();

  // Lower-degree basis functions of the span: degree 1 (i = s-1, s), degree 2 (i = s-2..s).
  const double n1_lo = (u[s + 1] - t) / (u[s + 1] - u[s]);
  const double n1_hi = (t - u[s]) / (u[s + 1] - u[s]);
  double n2[3];
  n2[0] = (u[s + 1] - t) / (u[s + 1] - u[s - 1]) * n1_lo;
  n2[1] =
      (t - u[s - 1]) / (u[s + 1] - u[s - 1]) * n1_lo + (u[s + 2] - t) / (u[s + 2] - u[s]) * n1_hi;
  n2[2] = (t - u[s]) / (u[s + 2] - u[s]) * n1_hi;
  double n3[4];
  n3[0] = (u[s + 1] - t) / (u[s + 1] - u[s - 2]) * n2[0];
  n3[1] = (t - u[s - 2]) / (u[s + 1] - u[s - 2]) * n2[0] +
          (u[s + 2] - t) / (u[s + 2] - u[s - 1]) * n2[1];
  n3[2] =
      (t - u[s - 1]) / (u[s + 2] - u[s - 1]) * n2[1] + (u[s + 3] - t) / (u[s + 3] - u[s]) * n2[2];
  n3[3] = (t - u[s]) / (u[s + 3] - u[s]) * n2[2];

  // Derivative control points: d_i = 3 (c_i - c_{i-1}) / (u_{i+3} - u_i) on degree-2 basis,
  // e_i = 2 (d_i - d_{i-1}) / (u_{i+2} - u_i) on degree-1 basis. Simple interior knots keep
  // every denominator positive.
  double d[3];
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t i = s - 2 + k;
    d[k] = 3.0 * (c[i] - c[i - 1]) / (u[i + 3] - u[i]);
  }
  const double e_lo = 2.0 * (d[1] - d[0]) / (u[s + 1] - u[s - 1]);
  const double e_hi = 2.0 * (d[2] - d[1]) / (u[s + 2] - u[s]);

  SplineSample out;
  out.value = n3[0] * c[s - 3] + n3[1] * c[s - 2] + n3[2] * c[s - 1] + n3[3] * c[s];
  out.first = n2[0] * d[0] + n2[1] * d[1] + n2[2] * d[2];
  out.second = n1_lo * e_lo + n1_hi * e_hi;
  return out;
}

double CubicBSpline::value(double t) const noexcept { return evaluate(t).value; }

}  // namespace mocap::motion
