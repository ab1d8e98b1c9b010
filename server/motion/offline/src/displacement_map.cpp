#include "mocap/motion/displacement_map.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "mocap/motion/multilevel_bspline.hpp"

namespace mocap::motion {

std::vector<double> fill_displacement(std::span<const double> displacement,
                                      std::span<const char> constrained,
                                      std::span<const double> step_weights) {
  const std::size_t n = displacement.size();
  if (!step_weights.empty() && step_weights.size() != n)
    throw std::invalid_argument("displacement map: " + std::to_string(n) + " values but " +
                                std::to_string(step_weights.size()) + " step weights");
  for (const double w : step_weights)
    if (!std::isfinite(w) || !(w > 0.0))
      throw std::invalid_argument("displacement map: step weights must be finite and > 0");
  // Cumulative weight up to frame f (the step into frame f has weight step_weights[f]).
  std::vector<double> cumulative(n, 0.0);
  for (std::size_t f = 1; f < n; ++f)
    cumulative[f] = cumulative[f - 1] + (step_weights.empty() ? 1.0 : step_weights[f]);
  std::vector<double> filled(n, 0.0);
  std::size_t previous = n;  // last constrained frame seen (n: none yet)
  for (std::size_t f = 0; f < n; ++f) {
    if (!constrained[f]) continue;
    filled[f] = displacement[f];
    const std::size_t gap_begin = previous == n ? 0 : previous + 1;
    for (std::size_t g = gap_begin; g < f; ++g) {
      if (previous == n) {
        filled[g] = displacement[f];
        continue;
      }
      const double u =
          (cumulative[g] - cumulative[previous]) / (cumulative[f] - cumulative[previous]);
      const double s = u * u * (3.0 - 2.0 * u);
      filled[g] = displacement[previous] + s * (displacement[f] - displacement[previous]);
    }
    previous = f;
  }
  if (previous != n)
    for (std::size_t g = previous + 1; g < n; ++g) filled[g] = displacement[previous];
  return filled;
}

DisplacementMap smooth_displacement(std::span<const double> displacement,
                                    std::span<const char> constrained, double dt,
                                    const DisplacementMapOptions& options,
                                    std::span<const double> step_weights) {
  if (constrained.size() != displacement.size())
    throw std::invalid_argument("displacement map: " + std::to_string(displacement.size()) +
                                " values but " + std::to_string(constrained.size()) + " flags");
  if (!std::isfinite(dt) || dt <= 0.0)
    throw std::invalid_argument("displacement map: dt must be positive");
  if (!std::isfinite(options.tolerance) || options.tolerance <= 0.0)
    throw std::invalid_argument("displacement map: tolerance must be finite and > 0");
  for (std::size_t f = 0; f < displacement.size(); ++f)
    if (constrained[f] && !std::isfinite(displacement[f]))
      throw std::invalid_argument("displacement map: value at frame " + std::to_string(f) +
                                  " is not finite");

  DisplacementMap map;
  map.values = fill_displacement(displacement, constrained, step_weights);
  bool all_zero = true;
  for (const double v : map.values) all_zero = all_zero && v == 0.0;
  if (all_zero || map.values.size() < 2) return map;

  const UniformSamples samples{0.0, dt, map.values};
  MultilevelFitOptions fit;
  fit.tolerance = options.tolerance;
  fit.coarse_control_points = options.coarse_control_points;
  fit.max_levels = options.max_levels;
  MultilevelBSpline spline = fit_multilevel(samples, fit);
  // The halving hierarchy can stop short of the sample count; a last level with one control
  // point per sample then takes up what is left, so constrained frames are always met.
  if (max_abs_error(spline, samples) > options.tolerance) {
    std::vector<double> residual(map.values.size());
    for (std::size_t f = 0; f < residual.size(); ++f)
      residual[f] = map.values[f] - spline.value(samples.time(f));
    std::vector<CubicBSpline> levels(spline.levels().begin(), spline.levels().end());
    levels.push_back(interpolate(UniformSamples{0.0, dt, residual}));
    spline = MultilevelBSpline(std::move(levels));
  }
  map.levels = spline.level_count();
  std::vector<double> values(map.values.size());
  for (std::size_t f = 0; f < values.size(); ++f) {
    values[f] = spline.value(samples.time(f));
    map.max_error = std::max(map.max_error, std::abs(values[f] - map.values[f]));
  }
  map.values = std::move(values);
  return map;
}

}  // namespace mocap::motion
