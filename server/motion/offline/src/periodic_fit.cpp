#include "mocap/motion/periodic_fit.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "spline_checks.hpp"
#include "spline_normal_equations.hpp"

namespace mocap::motion {

namespace {

void validate_periodic_arguments(const UniformSamples& samples, double period,
                                 std::size_t control_points, const FitOptions& options) {
  validate_samples(samples);
  spline_checks::require_positive(period, "period");
  if (control_points < PeriodicCubicBSpline::kMinControlPoints)
    throw std::invalid_argument("control_points: a periodic cubic B-spline needs at least 4 (got " +
                                std::to_string(control_points) + ")");
  if (!(std::isfinite(options.smoothing) && options.smoothing >= 0.0))
    throw std::invalid_argument("options.smoothing must be finite and >= 0 (got " +
                                std::to_string(options.smoothing) + ")");
}

PeriodicCubicBSpline solve_periodic(const UniformSamples& samples, double period, std::size_t n,
                                    double smoothing, bool with_drift) {
  SplineNormalEquations equations(n, /*cyclic=*/true, with_drift ? 1 : 0);
  // Same phase arithmetic as PeriodicCubicBSpline::evaluate, so fit and evaluation agree on
  // which segment a sample falls in.
  const double segments_per_time = static_cast<double>(n) / period;
  const auto count = static_cast<double>(n);
  double basis[4];
  double first[4];
  double second[4];
  for (std::size_t i = 0; i < samples.values.size(); ++i) {
    const double t = samples.time(i);
    double phase = (t - samples.t0) * segments_per_time;
    phase -= std::floor(phase / count) * count;
    if (!(phase >= 0.0)) phase = 0.0;
    auto segment = static_cast<std::size_t>(phase);
    if (segment >= n) segment = n - 1;
    PeriodicCubicBSpline::segment_basis(phase - static_cast<double>(segment), basis, first, second);
    const double drift_coefficient[1] = {t - samples.t0};
    equations.add_sample(
        segment + n - 1, basis, samples.values[i],
        with_drift ? std::span<const double>(drift_coefficient) : std::span<const double>());
  }
  // The jump of s''' at knot j is (n / period)^3 times the 4th difference of the control
  // points around j; penalised in its dimensionless form. Its null space is the constants.
  constexpr double kFourthDifference[5] = {1.0, -4.0, 6.0, -4.0, 1.0};
  const double lambda = smoothing * equations.mean_control_diagonal();
  for (std::size_t j = 0; j < n; ++j)
    equations.add_penalty_row(j + n - 2, kFourthDifference, lambda);
  std::vector<double> solution = equations.solve();
  const double drift_rate = with_drift ? solution.back() : 0.0;
  solution.resize(n);
  return PeriodicCubicBSpline(samples.t0, period, std::move(solution), drift_rate);
}

// Slope (per sample) at values[anchor] of the least-squares parabola through `values`. A
// parabola, not a line, so the end curvature does not bias a one-sided estimate.
double slope_at(std::span<const double> values, std::size_t anchor) {
  // Normal equations of a + b x + c x^2 with x = i - anchor, solved by Cramer's rule.
  double s[5] = {};  // sums of x^0..x^4
  double r[3] = {};  // sums of y x^0..x^2
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double x = static_cast<double>(i) - static_cast<double>(anchor);
    double power = 1.0;
    for (std::size_t k = 0; k < 5; ++k) {
      s[k] += power;
      if (k < 3) r[k] += values[i] * power;
      power *= x;
    }
  }
  const auto det3 = [](double a, double b, double c, double d, double e, double f, double g,
                       double h, double i) {
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  };
  const double det = det3(s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4]);
  return det3(s[0], r[0], s[2], s[1], r[1], s[3], s[2], r[2], s[4]) / det;
}

}  // namespace

PeriodicCubicBSpline fit_periodic(const UniformSamples& samples, double period,
                                  std::size_t control_points, const FitOptions& options) {
  validate_periodic_arguments(samples, period, control_points, options);
  return solve_periodic(samples, period, control_points, options.smoothing, false);
}

PeriodicCubicBSpline fit_periodic_with_drift(const UniformSamples& samples, double period,
                                             std::size_t control_points,
                                             const FitOptions& options) {
  validate_periodic_arguments(samples, period, control_points, options);
  return solve_periodic(samples, period, control_points, options.smoothing, true);
}

double max_abs_error(const PeriodicCubicBSpline& spline, const UniformSamples& samples) {
  double worst = 0.0;
  for (std::size_t i = 0; i < samples.values.size(); ++i)
    worst = std::max(worst, std::abs(spline.value(samples.time(i)) - samples.values[i]));
  return worst;
}

PeriodicToleranceFit fit_periodic_to_tolerance(const UniformSamples& samples, double period,
                                               double tolerance, bool with_drift,
                                               const FitOptions& options) {
  validate_periodic_arguments(samples, period, 4, options);
  spline_checks::require_positive(tolerance, "tolerance");
  // Distinct sample phases bound the useful control point count: when the period is a whole
  // number k of sample steps, the samples sit on k phases only.
  const std::size_t m = samples.values.size();
  const double steps = period / samples.dt;
  std::size_t most = m;
  if (std::abs(steps - std::round(steps)) < 1e-9 * steps)
    most = std::min(m, static_cast<std::size_t>(std::round(steps)));
  most = std::max<std::size_t>(most, 4);

  std::size_t n = std::clamp<std::size_t>(m / 16, 4, most);
  for (;;) {
    PeriodicCubicBSpline spline = solve_periodic(samples, period, n, options.smoothing, with_drift);
    double error = max_abs_error(spline, samples);
    if (error <= tolerance) return {std::move(spline), error};
    if (n == most) {
      // One control point per phase: interpolation without smoothing, when the samples
      // determine it (with drift and no closing sample they do not; keep the smoothed fit).
      try {
        PeriodicCubicBSpline exact = solve_periodic(samples, period, n, 0.0, with_drift);
        const double exact_error = max_abs_error(exact, samples);
        if (exact_error < error) return {std::move(exact), exact_error};
      } catch (const std::runtime_error&) {
      }
      return {std::move(spline), error};
    }
    n = std::min(most, std::max(n + 1, n * 5 / 4));
  }
}

std::vector<double> spread_seam_mismatch(std::span<const double> window,
                                         const SeamSpreadOptions& options) {
  const std::size_t m = window.size();
  if (m < 2)
    throw std::invalid_argument("window: need at least 2 samples (got " + std::to_string(m) + ")");
  spline_checks::require_all_finite(window, "window");
  const std::size_t slope_window = options.slope_window;
  if ((slope_window > 0 && slope_window < 3) || 2 * slope_window > m)
    throw std::invalid_argument("options.slope_window must be 0 or in [3, window size / 2] (got " +
                                std::to_string(slope_window) + " for " + std::to_string(m) +
                                " samples)");

  const double value_mismatch = window[m - 1] - window[0];
  double slope_mismatch = 0.0;  // per sample
  if (slope_window > 0)
    slope_mismatch = slope_at(window.subspan(m - slope_window), slope_window - 1) -
                     slope_at(window.subspan(0, slope_window), 0);

  const double duration = static_cast<double>(m - 1);  // in samples
  std::vector<double> out(m);
  for (std::size_t i = 0; i < m; ++i) {
    const double u = static_cast<double>(i) / duration;
    const double u3 = u * u * u;
    const double smoothstep = u3 * (10.0 - 15.0 * u + 6.0 * u * u);
    const double slope_hermite = u3 * (-4.0 + 7.0 * u - 3.0 * u * u);
    out[i] = window[i] - value_mismatch * smoothstep - slope_mismatch * duration * slope_hermite;
  }
  out[m - 1] = out[0];  // exactly closed, not just to rounding
  return out;
}

}  // namespace mocap::motion
