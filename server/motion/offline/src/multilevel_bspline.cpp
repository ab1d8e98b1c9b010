#include "mocap/motion/multilevel_bspline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "spline_checks.hpp"

namespace mocap::motion {

std::size_t multilevel_control_points(std::size_t coarse_control_points, std::size_t level) {
  if (coarse_control_points < CubicBSpline::kMinControlPoints)
    throw std::invalid_argument("coarse_control_points must be >= 4 (got " +
                                std::to_string(coarse_control_points) + ")");
  const std::size_t spans = coarse_control_points - 3;
  if (level >= 48 || spans > (std::numeric_limits<std::size_t>::max() >> 16) >> level)
    throw std::invalid_argument("level " + std::to_string(level) + " is too fine");
  return (spans << level) + 3;
}

MultilevelBSpline::MultilevelBSpline(std::vector<CubicBSpline> levels)
    : levels_(std::move(levels)) {
  if (levels_.empty()) throw std::invalid_argument("levels must not be empty");
  const double t0 = levels_.front().t0();
  const double t1 = levels_.front().t1();
  const double slack = 1e-9 * std::max(1.0, t1 - t0);
  for (std::size_t k = 1; k < levels_.size(); ++k)
    if (std::abs(levels_[k].t0() - t0) > slack || std::abs(levels_[k].t1() - t1) > slack)
      throw std::invalid_argument("levels[" + std::to_string(k) + "] spans [" +
                                  std::to_string(levels_[k].t0()) + ", " +
                                  std::to_string(levels_[k].t1()) + "], level 0 spans [" +
                                  std::to_string(t0) + ", " + std::to_string(t1) + "]");
}

const CubicBSpline& MultilevelBSpline::level(std::size_t k) const {
  if (k >= levels_.size())
    throw std::out_of_range("level " + std::to_string(k) + " of " + std::to_string(levels_.size()));
  return levels_[k];
}

double MultilevelBSpline::value(double t) const noexcept {
  double sum = 0.0;
  for (const CubicBSpline& level : levels_) sum += level.value(t);
  return sum;
}

double MultilevelBSpline::value(double t, std::span<const double> level_weights) const noexcept {
  double sum = 0.0;
  const std::size_t n = std::min(levels_.size(), level_weights.size());
  for (std::size_t k = 0; k < n; ++k)
    if (level_weights[k] != 0.0) sum += level_weights[k] * levels_[k].value(t);
  return sum;
}

SplineSample MultilevelBSpline::evaluate(double t) const noexcept {
  SplineSample sum;
  for (const CubicBSpline& level : levels_) {
    const SplineSample s = level.evaluate(t);
    sum.value += s.value;
    sum.first += s.first;
    sum.second += s.second;
  }
  return sum;
}

SplineSample MultilevelBSpline::evaluate(double t,
                                         std::span<const double> level_weights) const noexcept {
  SplineSample sum;
  const std::size_t n = std::min(levels_.size(), level_weights.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double w = level_weights[k];
    if (w == 0.0) continue;
    const SplineSample s = levels_[k].evaluate(t);
    sum.value += w * s.value;
    sum.first += w * s.first;
    sum.second += w * s.second;
  }
  return sum;
}

std::size_t MultilevelBSpline::control_point_count() const noexcept {
  std::size_t n = 0;
  for (const CubicBSpline& level : levels_) n += level.control_point_count();
  return n;
}

bool MultilevelBSpline::add_residual_level(const UniformSamples& samples,
                                           std::size_t control_points, const FitOptions& fit) {
  const std::size_t most = std::max<std::size_t>(4, samples.values.size());
  if (control_points < CubicBSpline::kMinControlPoints || control_points > most) return false;
  std::vector<double> residual(samples.values.size());
  for (std::size_t i = 0; i < residual.size(); ++i)
    residual[i] = samples.values[i] - value(samples.time(i));
  levels_.push_back(fit_uniform({samples.t0, samples.dt, residual}, control_points, fit));
  return true;
}

void MultilevelBSpline::add_interpolating_level(const UniformSamples& samples) {
  std::vector<double> residual(samples.values.size());
  for (std::size_t i = 0; i < residual.size(); ++i)
    residual[i] = samples.values[i] - value(samples.time(i));
  levels_.push_back(interpolate({samples.t0, samples.dt, residual}));
}

MultilevelBSpline fit_multilevel(const UniformSamples& samples, const MultilevelFitOptions& o) {
  if (!(std::isfinite(o.tolerance) && o.tolerance > 0.0))
    throw std::invalid_argument("options.tolerance must be finite and > 0 (got " +
                                std::to_string(o.tolerance) + ")");
  if (o.max_levels < 1) throw std::invalid_argument("options.max_levels must be >= 1 (got 0)");
  validate_samples(samples, "samples");
  const std::size_t most = std::max<std::size_t>(4, samples.values.size());
  if (o.coarse_control_points < CubicBSpline::kMinControlPoints || o.coarse_control_points > most)
    throw std::invalid_argument("options.coarse_control_points must be in [4, " +
                                std::to_string(most) + "] for " +
                                std::to_string(samples.values.size()) + " samples (got " +
                                std::to_string(o.coarse_control_points) + ")");

  MultilevelBSpline spline;
  for (std::size_t k = 0; k < o.max_levels; ++k) {
    if (k >= 48) break;
    if (!spline.add_residual_level(samples, multilevel_control_points(o.coarse_control_points, k),
                                   o.fit))
      break;
    if (max_abs_error(spline, samples) <= o.tolerance) break;
  }
  return spline;
}

double max_abs_error(const MultilevelBSpline& spline, const UniformSamples& samples) {
  double worst = 0.0;
  for (std::size_t i = 0; i < samples.values.size(); ++i)
    worst = std::max(worst, std::abs(spline.value(samples.time(i)) - samples.values[i]));
  return worst;
}

namespace {

std::vector<CubicBSpline> copy_levels(const MultilevelBSpline& spline) {
  return {spline.levels().begin(), spline.levels().end()};
}

CubicBSpline with_control_points(const CubicBSpline& level, std::vector<double> control) {
  if (level.has_uniform_knots()) return CubicBSpline::uniform(level.t0(), level.t1(), control);
  return CubicBSpline::with_interior_knots(level.t0(), level.t1(), level.interior_knots(),
                                           std::move(control));
}

void require_split(std::size_t split, std::size_t levels, const char* what) {
  if (split < 1 || split > levels)
    throw std::invalid_argument(std::string(what) + " must be in [1, " + std::to_string(levels) +
                                "] (got " + std::to_string(split) + ")");
}

}  // namespace

MultilevelBSpline offset_low_band(const MultilevelBSpline& spline, double offset) {
  if (spline.level_count() == 0) throw std::invalid_argument("spline has no levels");
  spline_checks::require_finite(offset, "offset");
  std::vector<CubicBSpline> levels = copy_levels(spline);
  std::vector<double> control(levels[0].control_points().begin(), levels[0].control_points().end());
  for (double& c : control) c += offset;
  levels[0] = with_control_points(levels[0], std::move(control));
  return MultilevelBSpline(std::move(levels));
}

MultilevelBSpline scale_low_band(const MultilevelBSpline& spline, std::size_t split, double factor,
                                 double pivot) {
  require_split(split, spline.level_count(), "split");
  spline_checks::require_finite(factor, "factor");
  spline_checks::require_finite(pivot, "pivot");
  std::vector<CubicBSpline> levels = copy_levels(spline);
  for (std::size_t k = 0; k < split; ++k) {
    // Only level 0 carries the pivot, so the sum of the low band maps affinely.
    const double shift = k == 0 ? pivot * (1.0 - factor) : 0.0;
    std::vector<double> control(levels[k].control_points().begin(),
                                levels[k].control_points().end());
    for (double& c : control) c = factor * c + shift;
    levels[k] = with_control_points(levels[k], std::move(control));
  }
  return MultilevelBSpline(std::move(levels));
}

MultilevelBSpline transplant_high_bands(const MultilevelBSpline& low, const MultilevelBSpline& high,
                                        std::size_t split) {
  if (low.level_count() == 0 || high.level_count() == 0)
    throw std::invalid_argument("transplant_high_bands: both splines need levels");
  if (split < 1) throw std::invalid_argument("split must be >= 1 (got 0)");
  // A low spline with fewer levels than `split` contributes all it has.
  const std::size_t keep = std::min(split, low.level_count());
  std::vector<CubicBSpline> levels(low.levels().begin(), low.levels().begin() + keep);
  const double a0 = low.t0(), a1 = low.t1();
  const double b0 = high.t0(), b1 = high.t1();
  for (std::size_t k = split; k < high.level_count(); ++k) {
    const CubicBSpline& h = high.level(k);
    std::vector<double> control(h.control_points().begin(), h.control_points().end());
    if (h.has_uniform_knots()) {
      levels.push_back(CubicBSpline::uniform(a0, a1, std::move(control)));
    } else {
      std::vector<double> interior;
      for (double u : h.interior_knots()) interior.push_back(a0 + (u - b0) * (a1 - a0) / (b1 - b0));
      levels.push_back(CubicBSpline::with_interior_knots(a0, a1, interior, std::move(control)));
    }
  }
  return MultilevelBSpline(std::move(levels));
}

}  // namespace mocap::motion
