#pragma once
// Multilevel (hierarchical) B-splines in the manner of Lee, Wolberg & Shin (1997): a channel is
// the sum of uniform clamped cubic B-splines over one domain, where level k has
// (coarse_control_points - 3) * 2^k spans. Level 0 fits the samples; each finer level fits the
// residual the levels above left. Low levels hold the smooth gesture, high levels the detail, so
// evaluating a subset or a weighting of levels is frequency-band filtering. See
// docs/multilevel.md.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/motion/bspline.hpp"
#include "mocap/motion/spline_fit.hpp"

namespace mocap::motion {

struct MultilevelFitOptions {
  double tolerance = 0.0;                 // stop when max |residual| <= tolerance (> 0, finite)
  std::size_t coarse_control_points = 4;  // level 0 (uniform knots); >= 4
  std::size_t max_levels = 10;            // level k has spans halved k times; >= 1
  FitOptions fit{};                       // per-level least squares (spline_fit.hpp)
};

// Control points of level k for a coarse count n0: (n0 - 3) * 2^k + 3.
std::size_t multilevel_control_points(std::size_t coarse_control_points, std::size_t level);

class MultilevelBSpline {
 public:
  MultilevelBSpline() = default;
  // Levels must be non-empty and share one domain [t0, t1] (to 1e-9 of its length); they need
  // not follow the halving rule (edited or transplanted levels). Throws std::invalid_argument.
  explicit MultilevelBSpline(std::vector<CubicBSpline> levels);

  std::size_t level_count() const noexcept { return levels_.size(); }
  const CubicBSpline& level(std::size_t k) const;  // throws std::out_of_range
  std::span<const CubicBSpline> levels() const noexcept { return levels_; }

  // Sum of all levels (0 for an empty spline).
  double value(double t) const noexcept;
  // sum_k w_k level_k(t); levels beyond level_weights.size() get weight 0.
  double value(double t, std::span<const double> level_weights) const noexcept;
  SplineSample evaluate(double t) const noexcept;
  SplineSample evaluate(double t, std::span<const double> level_weights) const noexcept;

  std::size_t control_point_count() const noexcept;  // over all levels
  double t0() const noexcept { return levels_.empty() ? 0.0 : levels_.front().t0(); }
  double t1() const noexcept { return levels_.empty() ? 0.0 : levels_.front().t1(); }

  // Appends one level with `control_points` uniform control points fitted to the residual of
  // the current sum at the samples. Returns false (and adds nothing) when the samples cannot
  // determine that many control points (more than the sample count).
  bool add_residual_level(const UniformSamples& samples, std::size_t control_points,
                          const FitOptions& fit = {});
  // Appends the exact interpolant of the residual (one control point per sample, averaged
  // knots): the sum then matches every sample. The fallback when uniform levels run out.
  void add_interpolating_level(const UniformSamples& samples);

 private:
  std::vector<CubicBSpline> levels_;
};

// Lee, Wolberg & Shin 1997: fit level 0, then each finer level fits the residual left above,
// until max |residual| <= tolerance, max_levels is reached, or the next level would have more
// control points than samples. Throws std::invalid_argument naming the bad field
// ("options.tolerance", "options.coarse_control_points", "options.max_levels") or the samples.
MultilevelBSpline fit_multilevel(const UniformSamples& samples, const MultilevelFitOptions& o);

// max_i |s(t_i) - y_i| over all levels.
double max_abs_error(const MultilevelBSpline& spline, const UniformSamples& samples);

// Band editing. Each returns a new spline; levels are [0, split) "low" and [split, ...) "high".
// Low band + offset (adds `offset` to every control point of level 0: a constant shift, by the
// partition of unity). Throws std::invalid_argument if the spline is empty or offset not finite.
MultilevelBSpline offset_low_band(const MultilevelBSpline& spline, double offset);
// Low band scaled about `pivot`: low(t) -> pivot + factor (low(t) - pivot), high bands kept.
// Needs 1 <= split <= level_count and finite factor/pivot.
MultilevelBSpline scale_low_band(const MultilevelBSpline& spline, std::size_t split, double factor,
                                 double pivot = 0.0);
// Low levels of `low` plus the high levels of `high`, the latter time-normalised onto low's
// domain: level k of `high` keeps its control points and is re-parameterised from
// [high.t0, high.t1] to [low.t0, low.t1] (an affine time map, so the detail is stretched or
// compressed by the ratio of durations). Needs split >= 1; a `low` with fewer levels than
// `split` contributes all of them.
MultilevelBSpline transplant_high_bands(const MultilevelBSpline& low, const MultilevelBSpline& high,
                                        std::size_t split);

}  // namespace mocap::motion
