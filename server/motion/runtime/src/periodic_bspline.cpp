#include "mocap/motion/periodic_bspline.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "spline_checks.hpp"

namespace mocap::motion {

PeriodicCubicBSpline::PeriodicCubicBSpline(double t0, double period,
                                           std::vector<double> control_points, double drift_rate)
    : t0_(t0), period_(period), control_(std::move(control_points)), drift_rate_(drift_rate) {
  spline_checks::require_finite(t0_, "t0");
  spline_checks::require_positive(period_, "period");
  spline_checks::require_finite(drift_rate_, "drift_rate");
  if (control_.size() < kMinControlPoints)
    throw std::invalid_argument("control_points: a periodic cubic B-spline needs at least 4 (got " +
                                std::to_string(control_.size()) + ")");
  spline_checks::require_all_finite(control_, "control_points");
  segments_per_time_ = static_cast<double>(control_.size()) / period_;
}

void PeriodicCubicBSpline::segment_basis(double x, double (&value)[4], double (&first)[4],
                                         double (&second)[4]) noexcept {
  const double x2 = x * x;
  const double x3 = x2 * x;
  const double w = 1.0 - x;
  value[0] = w * w * w / 6.0;
  value[1] = (3.0 * x3 - 6.0 * x2 + 4.0) / 6.0;
  value[2] = (-3.0 * x3 + 3.0 * x2 + 3.0 * x + 1.0) / 6.0;
  value[3] = x3 / 6.0;
  first[0] = -0.5 * w * w;
  first[1] = 1.5 * x2 - 2.0 * x;
  first[2] = -1.5 * x2 + x + 0.5;
  first[3] = 0.5 * x2;
  second[0] = w;
  second[1] = 3.0 * x - 2.0;
  second[2] = 1.0 - 3.0 * x;
  second[3] = x;
}

SplineSample PeriodicCubicBSpline::evaluate(double t) const noexcept {
  if (!std::isfinite(t)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  const std::size_t n = control_.size();
  // Phase in segments, wrapped into [0, n). floor keeps negative times correct.
  double phase = (t - t0_) * segments_per_time_;
  phase -= std::floor(phase / static_cast<double>(n)) * static_cast<double>(n);
  // Times so far out that the wrap lost all precision (the remainder can be NaN, negative or
  // still huge): any phase in range is as good, and converting an out-of-range one is UB.
  if (!(phase >= 0.0 && phase < static_cast<double>(n))) phase = 0.0;
  auto segment = static_cast<std::size_t>(phase);
  if (segment >= n) segment = n - 1;  // phase rounded up to exactly n
  const double x = phase - static_cast<double>(segment);

  double b[4];
  double db[4];
  double ddb[4];
  segment_basis(x, b, db, ddb);
  SplineSample out;
  for (std::size_t k = 0; k < 4; ++k) {
    const double c = control_[(segment + n - 1 + k) % n];
    out.value += b[k] * c;
    out.first += db[k] * c;
    out.second += ddb[k] * c;
  }
  out.first *= segments_per_time_;
  out.second *= segments_per_time_ * segments_per_time_;
  out.value += drift_rate_ * (t - t0_);
  out.first += drift_rate_;
  return out;
}

double PeriodicCubicBSpline::value(double t) const noexcept { return evaluate(t).value; }

}  // namespace mocap::motion
