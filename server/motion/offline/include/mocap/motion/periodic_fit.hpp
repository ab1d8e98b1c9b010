#pragma once
// Fitting seamless cycles: periodic cubic B-splines, periodic plus linear drift, and spreading
// a seam mismatch over the cycle.
//
// A cycle window holds the samples of frames A..B where frame B is the same pose as frame A
// (so period = (B - A) * dt when the window is inclusive). The periodic fit is C2 across the
// seam by construction. Channels that accumulate (root horizontal translation, heading) use
// the drift form value(t) = rate * (t - t0) + periodic(t). See docs/splines.md.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/motion/periodic_bspline.hpp"
#include "mocap/motion/spline_fit.hpp"

namespace mocap::motion {

// Least squares with a cyclic penalty on the third-derivative jumps at the knots (4th
// differences of the control points); samples at any times (they wrap
// mod period). Needs 4 <= control_points. Throws std::invalid_argument naming the parameter
// (bad samples, period not finite and > 0, too few control points).
PeriodicCubicBSpline fit_periodic(const UniformSamples& samples, double period,
                                  std::size_t control_points, const FitOptions& options = {});

// Same with one extra unknown, the drift rate (unpenalised), fitted jointly.
PeriodicCubicBSpline fit_periodic_with_drift(const UniformSamples& samples, double period,
                                             std::size_t control_points,
                                             const FitOptions& options = {});

// max_i |s(t_i) - y_i| (drift included).
double max_abs_error(const PeriodicCubicBSpline& spline, const UniformSamples& samples);

struct PeriodicToleranceFit {
  PeriodicCubicBSpline spline;
  double max_error = 0.0;
};

// Grows the control point count (x1.25 per step, from max(4, samples / 16)) until
// max |fit - sample| <= tolerance or one control point per distinct sample phase is reached
// (that last fit has no smoothing). with_drift selects fit_periodic_with_drift.
PeriodicToleranceFit fit_periodic_to_tolerance(const UniformSamples& samples, double period,
                                               double tolerance, bool with_drift,
                                               const FitOptions& options = {});

struct SeamSpreadOptions {
  // Also match the end slope to the start slope, each estimated at the end sample from a
  // least-squares parabola over this many samples (0: match values only; otherwise >= 3 and
  // at most half the window).
  std::size_t slope_window = 6;
};

// For an inclusive cycle window (last sample = the pose of the first), returns
// y_i - d0 * S(u_i) - d1 * T * H(u_i), u_i = i / (n - 1), T = window duration, where
// d0 = y_last - y_first, d1 = slope_end - slope_start, S the quintic smoothstep and H the
// quintic Hermite with H(0) = H(1) = 0, H'(1) = 1. Both have zero 1st/2nd derivatives at the
// ends, so the correction adds no kink: the result closes (last == first) and, with a slope
// window, leaves the seam with matching slopes. Use for channels that should be periodic but
// do not quite close; for drifting channels fit the drift instead.
std::vector<double> spread_seam_mismatch(std::span<const double> window,
                                         const SeamSpreadOptions& options = {});

}  // namespace mocap::motion
