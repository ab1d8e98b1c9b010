#pragma once
// Least-squares fitting of clamped cubic B-splines to one channel sampled at uniform times.
//
// Minimises  sum_i (s(t_i) - y_i)^2 + lambda * sum_k (h_k^3 [s''']_k)^2  over the control
// points, where [s''']_k is the jump of the third derivative at interior knot k and h_k the
// local span width: a smoothness penalty that is zero on any cubic, so polynomials of degree
// <= 3 are reproduced exactly. The normal equations are banded (half-width 4) and solved with
// a sparse LDL^T factorisation; lambda = smoothing * mean diagonal of B^T B keeps the weight
// scale free. See docs/splines.md.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/motion/bspline.hpp"

namespace mocap::motion {

// values[i] is the channel at time t0 + i * dt.
struct UniformSamples {
  double t0 = 0.0;
  double dt = 1.0;
  std::span<const double> values;

  double time(std::size_t i) const noexcept { return t0 + dt * static_cast<double>(i); }
  double t1() const noexcept { return values.empty() ? t0 : time(values.size() - 1); }
};

struct FitOptions {
  // Relative weight of the third-derivative-jump penalty. The default is far below any mocap
  // noise yet keeps fits well-posed where spans hold too few samples. 0 disables it (then every
  // control point must be determined by the samples, or the fit throws std::runtime_error).
  double smoothing = 1e-10;
};

// Throws std::invalid_argument naming the parameter when: fewer than 2 values, a value is not
// finite (index named), dt not finite and > 0, t0 not finite, or smoothing negative/non-finite.
// `what` prefixes the messages (e.g. "channels[3]").
void validate_samples(const UniformSamples& samples, const char* what = "samples");

// Uniform knots with `control_points` control points (4 <= n <= max(4, sample count)).
// With 2 or 3 samples the result is interpolate(samples) (the line or parabola through them).
CubicBSpline fit_uniform(const UniformSamples& samples, std::size_t control_points,
                         const FitOptions& options = {});

// Given interior knots (strictly increasing, strictly inside the sample time range), e.g.
// from refinement. Uniform spacing is detected and keeps the O(1) lookup.
CubicBSpline fit_with_knots(const UniformSamples& samples, std::span<const double> interior_knots,
                            const FitOptions& options = {});

// Exact interpolation with one control point per sample (at least 4): knots by averaging
// sample times (Schoenberg-Whitney holds, so the system is non-singular); no smoothing.
// For 2 or 3 samples it is the line or parabola through them.
CubicBSpline interpolate(const UniformSamples& samples);

// max_i |s(t_i) - y_i|.
double max_abs_error(const CubicBSpline& spline, const UniformSamples& samples);

}  // namespace mocap::motion
