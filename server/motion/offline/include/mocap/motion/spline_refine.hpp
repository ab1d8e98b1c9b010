#pragma once
// Error-driven refinement: add knots where a fit is not good enough until it is.
//
// The driver owns the knots of every channel of a clip. Each round it hands the current fits
// to a *demand* callback, which fills demand(c, f) for every channel c and frame f; a value
// > 1 means "channel c is not good enough around frame f". The driver then bisects, in each
// such channel, every knot span holding a demanding frame, refits the changed channels, and
// asks again. The per-channel tolerance case is just demand = |fit - sample| / tolerance
// (fit_to_tolerances); a world-space bound plugs in through the same hook (e.g. via
// blame_weighted_residuals) without the driver knowing about skeletons.
//
// Termination: every round either inserts at least one knot or switches a channel to exact
// interpolation, knots are only inserted into spans at least dt wide (2 dt without smoothing)
// and a channel never exceeds one control point per sample; a channel that cannot be split
// further (or would exceed that) is replaced by its exact interpolant. See docs/splines.md.

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "mocap/motion/bspline.hpp"
#include "mocap/motion/spline_fit.hpp"

namespace mocap::motion {

// Channels of one clip on one uniform time grid: channels[c][f] at time t0 + f * dt.
struct ChannelGrid {
  double t0 = 0.0;
  double dt = 1.0;
  std::vector<std::span<const double>> channels;  // all the same length

  std::size_t channel_count() const noexcept { return channels.size(); }
  std::size_t frame_count() const noexcept {
    return channels.empty() ? 0 : channels.front().size();
  }
  UniformSamples channel(std::size_t c) const noexcept { return {t0, dt, channels[c]}; }
};

// Channel-major matrix of refinement demands, filled by the callback. Starts at 0.
class RefineDemand {
 public:
  RefineDemand(std::size_t channel_count, std::size_t frame_count);

  std::size_t channel_count() const noexcept { return channel_count_; }
  std::size_t frame_count() const noexcept { return frame_count_; }
  std::span<double> channel(std::size_t c) noexcept {
    return std::span<double>(values_).subspan(c * frame_count_, frame_count_);
  }
  std::span<const double> channel(std::size_t c) const noexcept {
    return std::span<const double>(values_).subspan(c * frame_count_, frame_count_);
  }
  double& at(std::size_t c, std::size_t f) noexcept { return values_[c * frame_count_ + f]; }
  double at(std::size_t c, std::size_t f) const noexcept { return values_[c * frame_count_ + f]; }
  void clear() noexcept;

 private:
  std::size_t channel_count_;
  std::size_t frame_count_;
  std::vector<double> values_;
};

// Fills `demand` for the current fits (fits[c] belongs to grid channel c). Must write finite,
// non-negative numbers; NaN or negative entries make refine() throw std::invalid_argument.
using DemandFn = std::function<void(std::span<const CubicBSpline> fits, RefineDemand& demand)>;

struct RefineOptions {
  // Starting uniform control point count per channel; 0 picks max(4, frames / 16). Clamped
  // to [4, max(4, frames)].
  std::size_t initial_control_points = 0;
  FitOptions fit{};
};

struct RefineResult {
  std::vector<CubicBSpline> splines;  // one per grid channel
  std::vector<bool> interpolated;     // channel fell back to exact interpolation
  std::size_t rounds = 0;             // demand evaluations
  double worst_demand = 0.0;          // max demand for the returned splines
  bool satisfied() const noexcept { return worst_demand <= 1.0; }
  std::size_t total_control_points() const noexcept;
};

// Throws std::invalid_argument for a bad grid (no channels, channels of different lengths,
// fewer than 2 frames, non-finite values or t0/dt) or a bad demand.
RefineResult refine(const ChannelGrid& grid, const DemandFn& demand_fn,
                    const RefineOptions& options = {});

// Per-channel max-error bound: demand = |fit - sample| / tolerances[c]. On return
// max |fit - sample| <= tolerances[c] at every frame of every channel (exact interpolation is
// the worst case). Tolerances must be finite and > 0.
RefineResult fit_to_tolerances(const ChannelGrid& grid, std::span<const double> tolerances,
                               const RefineOptions& options = {});

struct ToleranceFit {
  CubicBSpline spline;
  double max_error = 0.0;
  bool interpolated = false;
};

// Single channel form of fit_to_tolerances.
ToleranceFit fit_to_tolerance(const UniformSamples& samples, double tolerance,
                              const RefineOptions& options = {});

// Fills frame_errors[f] (size frame_count) with an error of the whole clip at frame f, e.g.
// the largest world-space joint position error of the fitted pose against the sampled one.
using FrameErrorFn =
    std::function<void(std::span<const CubicBSpline> fits, std::span<double> frame_errors)>;

// Adapter for errors that are only known per frame: where frame_error[f] > tolerance, the
// blame goes to channels by their weighted residual w_c * |fit_c(t_f) - y_cf| relative to the
// largest one at that frame: demand(c, f) = frame_error / tolerance * share_c, so the worst
// contributor is always refined and the others when their share is large enough. Weights
// convert channel units into the error's units (e.g. a lever arm in length per degree).
// `grid` is copied (it only holds views; the data must outlive the returned function).
DemandFn blame_weighted_residuals(const ChannelGrid& grid, FrameErrorFn frame_error,
                                  double tolerance, std::vector<double> channel_weights);

}  // namespace mocap::motion
