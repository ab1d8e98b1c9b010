#pragma once
// Uniform (unclamped) cubic B-splines on [0, duration], the channel form of fitted clips.
//
// n >= 4 control points, n - 3 equal spans of width h = duration / (n - 3); span j covers
// [j h, (j + 1) h] and blends control points j..j+3 with the uniform cubic basis, so every
// span uses the same four polynomials and a lookup is one multiply. No knot vector is stored.

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

namespace mocap::motion::detail {

// b_0..b_3 at x in [0, 1] (they sum to 1 and are >= 0).
inline void uniform_cubic_basis(double x, double (&b)[4]) noexcept {
  const double x2 = x * x;
  const double x3 = x2 * x;
  const double w = 1.0 - x;
  b[0] = w * w * w * (1.0 / 6.0);
  b[1] = (3.0 * x3 - 6.0 * x2 + 4.0) * (1.0 / 6.0);
  b[2] = (-3.0 * x3 + 3.0 * x2 + 3.0 * x + 1.0) * (1.0 / 6.0);
  b[3] = x3 * (1.0 / 6.0);
}

// First control point index and the local parameter for `u` = t / h, clamped to the domain.
struct UniformSpan {
  std::size_t first = 0;
  double x = 0.0;
};

inline UniformSpan uniform_span(double u, std::size_t control_points) noexcept {
  const auto last = static_cast<double>(control_points - 4);
  u = std::clamp(u, 0.0, last + 1.0);
  const double j = std::min(static_cast<double>(static_cast<std::size_t>(u)), last);
  return {static_cast<std::size_t>(j), u - j};
}

// Least-squares fit of n uniform control points to samples y_f at t_f = f dt spanning
// [0, (frames - 1) dt], with the fourth-difference smoothness penalty of spline_fit (relative
// weight `smoothing`, zero on cubics; a second-difference one below 4 samples). Needs
// frames >= 2 and 4 <= n; n above frames + 2 gains nothing.
std::vector<double> fit_uniform_cubic(std::span<const double> samples, std::size_t control_points,
                                      double smoothing = 1e-10);

// Value at frame f of the uniform spline through `control_points` over frames 0..frames-1.
double uniform_cubic_at_frame(std::span<const double> control_points, std::size_t frames,
                              std::size_t frame) noexcept;

}  // namespace mocap::motion::detail
