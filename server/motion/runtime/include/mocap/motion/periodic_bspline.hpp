#pragma once
// Periodic uniform cubic B-spline plus an optional linear drift, the runtime form of a cycle.
//
//   value(t) = drift_rate * (t - t0) + sum_k c_k B((t - t0) / h - k),   h = period / n,
//
// with control point indices taken mod n, so the periodic part is C2 everywhere, the seam at
// t0 + m * period included, by construction. The drift term makes channels such as root
// horizontal translation accumulate drift_rate * period per cycle. Control point k peaks at
// t0 + k * h. Evaluation at any t wraps in O(1) and allocates nothing.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/motion/bspline.hpp"

namespace mocap::motion {

class PeriodicCubicBSpline {
 public:
  static constexpr std::size_t kMinControlPoints = 4;

  // Throws std::invalid_argument naming the bad parameter (non-finite t0/drift, period <= 0,
  // fewer than 4 or non-finite control points).
  PeriodicCubicBSpline(double t0, double period, std::vector<double> control_points,
                       double drift_rate = 0.0);

  SplineSample evaluate(double t) const noexcept;  // any t; NaN gives NaN fields
  double value(double t) const noexcept;

  double t0() const noexcept { return t0_; }
  double period() const noexcept { return period_; }
  double drift_rate() const noexcept { return drift_rate_; }
  double drift_per_period() const noexcept { return drift_rate_ * period_; }
  std::size_t control_point_count() const noexcept { return control_.size(); }
  std::span<const double> control_points() const noexcept { return control_; }

  // Uniform cubic B-spline basis on one segment, local x in [0, 1): weights of control points
  // j-1, j, j+1, j+2 for segment j and their derivatives with respect to x. Used by fitting.
  static void segment_basis(double x, double (&value)[4], double (&first)[4],
                            double (&second)[4]) noexcept;

 private:
  double t0_;
  double period_;
  std::vector<double> control_;
  double drift_rate_;
  double segments_per_time_;  // n / period
};

}  // namespace mocap::motion
