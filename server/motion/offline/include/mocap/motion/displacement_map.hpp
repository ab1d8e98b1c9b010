#pragma once
// Motion displacement maps (Lee & Shin 1999): corrections known at constrained frames, spread
// smoothly over the whole clip and represented as a multilevel B-spline.
//
// Unconstrained frames between two constrained runs are filled by a smoothstep from the value
// at one run's end to the value at the next run's start (held constant before the first and
// after the last run), so the filled signal is continuous with zero slope at every run
// boundary; the multilevel fit (coarse level over the whole clip, each finer level fitting the
// residual) then reproduces it to the tolerance. The result has no jump anywhere, in
// particular not where a constraint begins or ends.

#include <cstddef>
#include <span>
#include <vector>

namespace mocap::motion {

struct DisplacementMapOptions {
  double tolerance = 1e-4;  // max |map - filled samples|, in the channel's units; > 0
  std::size_t coarse_control_points = 4;
  std::size_t max_levels = 12;
};

struct DisplacementMap {
  std::vector<double> values;  // the map at every frame
  std::size_t levels = 0;      // multilevel B-spline levels used (0: all zero, no fit needed)
  double max_error = 0.0;      // max |values - filled samples| over all frames
};

// `displacement` is read only where constrained[f] != 0. `step_weights` (empty: uniform)
// gives, per frame f, how much of a gap's change the step f-1 -> f may take: the smoothstep runs
// over the gap's cumulative weight instead of its frame count, so frames of weight ~0 keep the
// filled value still (the retarget weights a frame by how far the motion's own step there is
// below the source's largest, so the fill does not add to the largest steps). Weights must be
// finite and > 0. Throws std::invalid_argument for sizes that differ, non-finite constrained
// values, bad weights, dt not positive or a bad tolerance.
DisplacementMap smooth_displacement(std::span<const double> displacement,
                                    std::span<const char> constrained, double dt,
                                    const DisplacementMapOptions& options = {},
                                    std::span<const double> step_weights = {});

// The filled signal alone (exposed for tests and plots).
std::vector<double> fill_displacement(std::span<const double> displacement,
                                      std::span<const char> constrained,
                                      std::span<const double> step_weights = {});

}  // namespace mocap::motion
