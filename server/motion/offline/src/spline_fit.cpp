#include "mocap/motion/spline_fit.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "spline_checks.hpp"
#include "spline_normal_equations.hpp"

namespace mocap::motion {

namespace {

void validate_smoothing(double smoothing) {
  if (!(std::isfinite(smoothing) && smoothing >= 0.0))
    throw std::invalid_argument("options.smoothing must be finite and >= 0 (got " +
                                std::to_string(smoothing) + ")");
}

// Weights of c_{s-3..s} in the (constant) third derivative on span s, from the derivative
// control point recurrences d_i = 3 (c_i - c_{i-1}) / (u_{i+3} - u_i), e_i = 2 (d_i - d_{i-1})
// / (u_{i+2} - u_i), s''' = (e_s - e_{s-1}) / (u_{s+1} - u_s).
void third_derivative_weights(std::span<const double> u, std::size_t s, double (&w)[4]) {
  double d[3][4] = {};
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t i = s - 2 + k;
    const double f = 3.0 / (u[i + 3] - u[i]);
    d[k][k + 1] += f;
    d[k][k] -= f;
  }
  double e[2][4];
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t i = s - 1 + k;
    const double g = 2.0 / (u[i + 2] - u[i]);
    for (std::size_t j = 0; j < 4; ++j) e[k][j] = g * (d[k + 1][j] - d[k][j]);
  }
  const double h = 1.0 / (u[s + 1] - u[s]);
  for (std::size_t j = 0; j < 4; ++j) w[j] = h * (e[1][j] - e[0][j]);
}

// Smoothness penalty: the jump of s''' at every interior knot, made dimensionless by the cube
// of the local span width. It vanishes exactly on global cubics, so the penalty never biases a
// cubic, and it pins every control point the samples leave free (its null space, the cubics,
// is fixed by any 4 samples).
void add_third_derivative_jump_penalty(SplineNormalEquations& equations,
                                       std::span<const double> knots, std::size_t n,
                                       double lambda) {
  if (lambda == 0.0) return;
  for (std::size_t k = 4; k < n; ++k) {  // knots[k] is interior
    double right[4];
    double left[4];
    third_derivative_weights(knots, k, right);     // span k: c_{k-3..k}
    third_derivative_weights(knots, k - 1, left);  // span k-1: c_{k-4..k-1}
    const double width = 0.5 * (knots[k + 1] - knots[k - 1]);
    const double scale = width * width * width;
    double jump[5] = {};
    for (std::size_t j = 0; j < 4; ++j) {
      jump[j + 1] += scale * right[j];
      jump[j] -= scale * left[j];
    }
    equations.add_penalty_row(k - 4, jump, lambda);
  }
}

// Least squares on the clamped knot vector t0 x4, interior, t1 x4.
std::vector<double> solve_control_points(const UniformSamples& samples,
                                         std::span<const double> interior, double smoothing) {
  const std::size_t n = interior.size() + 4;
  std::vector<double> knots;
  knots.reserve(n + 4);
  knots.insert(knots.end(), 4, samples.t0);
  knots.insert(knots.end(), interior.begin(), interior.end());
  knots.insert(knots.end(), 4, samples.t1());

  SplineNormalEquations equations(n, /*cyclic=*/false);
  std::size_t span = 3;
  double basis[4];
  for (std::size_t i = 0; i < samples.values.size(); ++i) {
    const double t = samples.time(i);
    // Samples are sorted, so the span only moves forward.
    while (span < n - 1 && t >= knots[span + 1]) ++span;
    CubicBSpline::basis_values(knots, span, t, basis);
    equations.add_sample(span - 3, basis, samples.values[i]);
  }
  add_third_derivative_jump_penalty(equations, knots, n,
                                    smoothing * equations.mean_control_diagonal());
  return equations.solve();
}

void validate_interior_knots(const UniformSamples& samples, std::span<const double> interior) {
  spline_checks::require_all_finite(interior, "interior_knots");
  double previous = samples.t0;
  for (std::size_t i = 0; i < interior.size(); ++i) {
    if (!(interior[i] > previous))
      throw std::invalid_argument("interior_knots[" + std::to_string(i) +
                                  "] must be greater than the previous knot and the first "
                                  "sample time");
    previous = interior[i];
  }
  if (!interior.empty() && !(previous < samples.t1()))
    throw std::invalid_argument("interior_knots must all be less than the last sample time");
  if (interior.size() + 4 > std::max<std::size_t>(4, samples.values.size()))
    throw std::invalid_argument("interior_knots: " + std::to_string(interior.size() + 4) +
                                " control points for " + std::to_string(samples.values.size()) +
                                " samples (at most one per sample)");
}

}  // namespace

void validate_samples(const UniformSamples& samples, const char* what) {
  const std::string name(what);
  if (samples.values.size() < 2)
    throw std::invalid_argument(name + ".values: need at least 2 samples (got " +
                                std::to_string(samples.values.size()) + ")");
  spline_checks::require_finite(samples.t0, name + ".t0");
  spline_checks::require_positive(samples.dt, name + ".dt");
  spline_checks::require_all_finite(samples.values, name + ".values");
  if (!std::isfinite(samples.t1()))
    throw std::invalid_argument(name + ": last sample time is not finite");
}

CubicBSpline fit_uniform(const UniformSamples& samples, std::size_t control_points,
                         const FitOptions& options) {
  validate_samples(samples);
  validate_smoothing(options.smoothing);
  if (samples.values.size() < 4 && control_points == 4) return interpolate(samples);
  const std::size_t most = std::max<std::size_t>(4, samples.values.size());
  if (control_points < 4 || control_points > most)
    throw std::invalid_argument("control_points must be in [4, " + std::to_string(most) + "] for " +
                                std::to_string(samples.values.size()) + " samples (got " +
                                std::to_string(control_points) + ")");
  const std::size_t spans = control_points - 3;
  std::vector<double> interior(spans - 1);
  const double width = (samples.t1() - samples.t0) / static_cast<double>(spans);
  for (std::size_t i = 0; i < interior.size(); ++i)
    interior[i] = samples.t0 + width * static_cast<double>(i + 1);
  return CubicBSpline::uniform(samples.t0, samples.t1(),
                               solve_control_points(samples, interior, options.smoothing));
}

CubicBSpline fit_with_knots(const UniformSamples& samples, std::span<const double> interior_knots,
                            const FitOptions& options) {
  validate_samples(samples);
  validate_smoothing(options.smoothing);
  validate_interior_knots(samples, interior_knots);
  if (samples.values.size() < 4) return interpolate(samples);  // no interior knots possible
  return CubicBSpline::with_interior_knots(
      samples.t0, samples.t1(), interior_knots,
      solve_control_points(samples, interior_knots, options.smoothing));
}

CubicBSpline interpolate(const UniformSamples& samples) {
  validate_samples(samples);
  const auto& y = samples.values;
  const std::size_t m = y.size();
  if (m == 2) {
    // The line through both samples as a single Bezier segment.
    const double step = (y[1] - y[0]) / 3.0;
    return CubicBSpline::uniform(samples.t0, samples.t1(),
                                 {y[0], y[0] + step, y[0] + 2.0 * step, y[1]});
  }
  if (m == 3) {
    // The parabola through the samples (middle one at u = 1/2), degree-elevated to cubic.
    const double q1 = 2.0 * y[1] - 0.5 * (y[0] + y[2]);
    return CubicBSpline::uniform(samples.t0, samples.t1(),
                                 {y[0], (y[0] + 2.0 * q1) / 3.0, (2.0 * q1 + y[2]) / 3.0, y[2]});
  }
  // Knot averaging (de Boor): interior knot j is the mean of 3 consecutive sample times,
  // which satisfies Schoenberg-Whitney, so the square system is non-singular.
  std::vector<double> interior(m - 4);
  for (std::size_t j = 0; j < interior.size(); ++j)
    interior[j] = (samples.time(j + 1) + samples.time(j + 2) + samples.time(j + 3)) / 3.0;
  return CubicBSpline::with_interior_knots(samples.t0, samples.t1(), interior,
                                           solve_control_points(samples, interior, 0.0));
}

double max_abs_error(const CubicBSpline& spline, const UniformSamples& samples) {
  double worst = 0.0;
  for (std::size_t i = 0; i < samples.values.size(); ++i)
    worst = std::max(worst, std::abs(spline.value(samples.time(i)) - samples.values[i]));
  return worst;
}

}  // namespace mocap::motion
