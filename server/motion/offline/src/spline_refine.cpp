#include "mocap/motion/spline_refine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "spline_checks.hpp"

namespace mocap::motion {

RefineDemand::RefineDemand(std::size_t channel_count, std::size_t frame_count)
    : channel_count_(channel_count),
      frame_count_(frame_count),
      values_(channel_count * frame_count, 0.0) {}

void RefineDemand::clear() noexcept { std::fill(values_.begin(), values_.end(), 0.0); }

std::size_t RefineResult::total_control_points() const noexcept {
  std::size_t total = 0;
  for (const auto& spline : splines) total += spline.control_point_count();
  return total;
}

namespace {

void validate_grid(const ChannelGrid& grid) {
  if (grid.channels.empty())
    throw std::invalid_argument("grid.channels: need at least one channel");
  const std::size_t frames = grid.frame_count();
  for (std::size_t c = 0; c < grid.channel_count(); ++c) {
    const std::string name = "grid.channels[" + std::to_string(c) + "]";
    if (grid.channels[c].size() != frames)
      throw std::invalid_argument(name + ": has " + std::to_string(grid.channels[c].size()) +
                                  " frames but grid.channels[0] has " + std::to_string(frames));
    validate_samples(grid.channel(c), name.c_str());
  }
}

// Knots of one channel as refinement proceeds.
struct ChannelState {
  std::vector<double> interior;
  bool interpolated = false;
};

// Falls back to exact interpolation when the knots leave the fit singular (possible only
// without smoothing), so refinement never fails on data it could represent.
CubicBSpline fit_channel(const UniformSamples& samples, ChannelState& state,
                         const FitOptions& options) {
  if (!state.interpolated) {
    try {
      return fit_with_knots(samples, state.interior, options);
    } catch (const std::runtime_error&) {
      state.interpolated = true;
      state.interior.clear();
    }
  }
  return interpolate(samples);
}

std::vector<double> uniform_interior(const UniformSamples& samples, std::size_t control_points) {
  const std::size_t spans = control_points - 3;
  std::vector<double> interior(spans - 1);
  const double width = (samples.t1() - samples.t0) / static_cast<double>(spans);
  for (std::size_t i = 0; i < interior.size(); ++i)
    interior[i] = samples.t0 + width * static_cast<double>(i + 1);
  return interior;
}

// Bisects every span holding a demanding frame. Returns whether the channel changed.
// Spans are split down to half a sample step: locally more control points than samples is
// what fits an isolated spike, and the smoothing penalty pins the control points of spans
// without a sample. Without smoothing children must keep a sample each (2 dt).
bool refine_channel(const UniformSamples& samples, std::span<const double> demand,
                    const FitOptions& options, ChannelState& state) {
  if (state.interpolated) return false;  // already exact; nothing left to add
  const std::size_t frames = samples.values.size();
  std::vector<std::size_t> bad_spans;
  for (std::size_t f = 0; f < frames; ++f) {
    if (!(demand[f] > 1.0)) continue;
    const double t = samples.time(f);
    // Span k is [b_k, b_{k+1}] with b = t0, interior..., t1.
    const auto k = static_cast<std::size_t>(
        std::upper_bound(state.interior.begin(), state.interior.end(), t) - state.interior.begin());
    if (bad_spans.empty() || bad_spans.back() != k) bad_spans.push_back(k);
  }
  if (bad_spans.empty()) return false;
  bad_spans.erase(std::unique(bad_spans.begin(), bad_spans.end()), bad_spans.end());

  std::vector<double> added;
  const double narrowest = (options.smoothing > 0.0 ? 1.0 : 2.0) * samples.dt * (1.0 - 1e-9);
  for (const std::size_t k : bad_spans) {
    const double lo = k == 0 ? samples.t0 : state.interior[k - 1];
    const double hi = k == state.interior.size() ? samples.t1() : state.interior[k];
    if (hi - lo >= narrowest) added.push_back(0.5 * (lo + hi));
  }
  const std::size_t control_points = state.interior.size() + 4 + added.size();
  if (added.empty() || control_points > frames) {
    // Cannot split where it matters (or would exceed one control point per sample): the
    // exact interpolant is the end of the road.
    state.interpolated = true;
    state.interior.clear();
    return true;
  }
  state.interior.insert(state.interior.end(), added.begin(), added.end());
  std::sort(state.interior.begin(), state.interior.end());
  return true;
}

double checked_worst_demand(const RefineDemand& demand) {
  double worst = 0.0;
  for (std::size_t c = 0; c < demand.channel_count(); ++c)
    for (std::size_t f = 0; f < demand.frame_count(); ++f) {
      const double value = demand.at(c, f);
      if (!(std::isfinite(value) && value >= 0.0))
        throw std::invalid_argument("refine: demand_fn wrote " + std::to_string(value) +
                                    " for channel " + std::to_string(c) + ", frame " +
                                    std::to_string(f) + " (must be finite and >= 0)");
      worst = std::max(worst, value);
    }
  return worst;
}

}  // namespace

RefineResult refine(const ChannelGrid& grid, const DemandFn& demand_fn,
                    const RefineOptions& options) {
  validate_grid(grid);
  if (!demand_fn) throw std::invalid_argument("demand_fn must not be empty");
  const std::size_t channels = grid.channel_count();
  const std::size_t frames = grid.frame_count();
  const std::size_t most = std::max<std::size_t>(4, frames);
  const std::size_t initial = std::clamp<std::size_t>(
      options.initial_control_points == 0 ? frames / 16 : options.initial_control_points, 4, most);

  std::vector<ChannelState> states(channels);
  RefineResult result;
  result.splines.reserve(channels);
  for (std::size_t c = 0; c < channels; ++c) {
    states[c].interior = uniform_interior(grid.channel(c), initial);
    result.splines.push_back(fit_channel(grid.channel(c), states[c], options.fit));
  }

  RefineDemand demand(channels, frames);
  for (;;) {
    demand.clear();
    demand_fn(std::span<const CubicBSpline>(result.splines), demand);
    ++result.rounds;
    result.worst_demand = checked_worst_demand(demand);
    if (result.worst_demand <= 1.0) break;
    bool changed = false;
    for (std::size_t c = 0; c < channels; ++c) {
      if (!refine_channel(grid.channel(c), demand.channel(c), options.fit, states[c])) continue;
      result.splines[c] = fit_channel(grid.channel(c), states[c], options.fit);
      changed = true;
    }
    if (!changed) break;  // every demanding channel is already exact
  }
  result.interpolated.resize(channels);
  for (std::size_t c = 0; c < channels; ++c) result.interpolated[c] = states[c].interpolated;
  return result;
}

RefineResult fit_to_tolerances(const ChannelGrid& grid, std::span<const double> tolerances,
                               const RefineOptions& options) {
  validate_grid(grid);
  if (tolerances.size() != grid.channel_count())
    throw std::invalid_argument("tolerances: need one per channel (" +
                                std::to_string(grid.channel_count()) + "), got " +
                                std::to_string(tolerances.size()));
  for (std::size_t c = 0; c < tolerances.size(); ++c)
    spline_checks::require_positive(tolerances[c], "tolerances[" + std::to_string(c) + "]");

  const auto residual_demand = [&grid, tolerances](std::span<const CubicBSpline> fits,
                                                   RefineDemand& demand) {
    for (std::size_t c = 0; c < fits.size(); ++c) {
      const UniformSamples samples = grid.channel(c);
      const double inverse_tolerance = 1.0 / tolerances[c];
      std::span<double> row = demand.channel(c);
      for (std::size_t f = 0; f < row.size(); ++f)
        row[f] = std::abs(fits[c].value(samples.time(f)) - samples.values[f]) * inverse_tolerance;
    }
  };
  return refine(grid, residual_demand, options);
}

ToleranceFit fit_to_tolerance(const UniformSamples& samples, double tolerance,
                              const RefineOptions& options) {
  validate_samples(samples);
  spline_checks::require_positive(tolerance, "tolerance");
  ChannelGrid grid{samples.t0, samples.dt, {samples.values}};
  const double tolerances[1] = {tolerance};
  RefineResult result = fit_to_tolerances(grid, tolerances, options);
  ToleranceFit fit{std::move(result.splines.front()), 0.0, result.interpolated.front()};
  fit.max_error = max_abs_error(fit.spline, samples);
  return fit;
}

DemandFn blame_weighted_residuals(const ChannelGrid& grid, FrameErrorFn frame_error,
                                  double tolerance, std::vector<double> channel_weights) {
  validate_grid(grid);
  if (!frame_error) throw std::invalid_argument("frame_error must not be empty");
  spline_checks::require_positive(tolerance, "tolerance");
  if (channel_weights.size() != grid.channel_count())
    throw std::invalid_argument("channel_weights: need one per channel (" +
                                std::to_string(grid.channel_count()) + "), got " +
                                std::to_string(channel_weights.size()));
  for (std::size_t c = 0; c < channel_weights.size(); ++c)
    if (!(std::isfinite(channel_weights[c]) && channel_weights[c] >= 0.0))
      throw std::invalid_argument("channel_weights[" + std::to_string(c) +
                                  "] must be finite and >= 0");

  return [grid, frame_error = std::move(frame_error), tolerance,
          weights = std::move(channel_weights), errors = std::vector<double>(grid.frame_count()),
          blame = std::vector<double>(grid.channel_count())](std::span<const CubicBSpline> fits,
                                                             RefineDemand& demand) mutable {
    std::fill(errors.begin(), errors.end(), 0.0);
    frame_error(fits, errors);
    for (std::size_t f = 0; f < errors.size(); ++f) {
      if (!(std::isfinite(errors[f]) && errors[f] >= 0.0))
        throw std::invalid_argument("frame_error wrote " + std::to_string(errors[f]) +
                                    " for frame " + std::to_string(f) +
                                    " (must be finite and >= 0)");
      const double ratio = errors[f] / tolerance;
      if (ratio == 0.0) continue;
      const double t = grid.t0 + grid.dt * static_cast<double>(f);
      double largest = 0.0;
      for (std::size_t c = 0; c < blame.size(); ++c) {
        blame[c] = weights[c] * std::abs(fits[c].value(t) - grid.channels[c][f]);
        largest = std::max(largest, blame[c]);
      }
      // No channel is off at this frame (the error comes from elsewhere): refine them all
      // rather than report a violation as satisfied.
      for (std::size_t c = 0; c < blame.size(); ++c)
        demand.at(c, f) = largest > 0.0 ? ratio * blame[c] / largest : ratio;
    }
  };
}

}  // namespace mocap::motion
