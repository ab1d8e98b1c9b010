#pragma once
// Root adjustment for retargeting (after Lee & Shin 1999): a smooth offset of the root's
// translation that brings every planted foot within reach of its hip.
//
// Each constrained frame lists balls (hip + offset within `reach` of the ankle). The offset
// needed at one frame alone (projections onto the balls, from the current offset) is spread
// over neighbouring frames by a Gaussian window and the process repeats until no frame needs
// more: the result is smooth and as small as the window allows, where a per-frame offset would
// jump whenever a foot plants or lifts.

#include <cstddef>
#include <vector>

#include <glm/vec3.hpp>

namespace mocap::motion::detail {

struct ReachBall {
  glm::dvec3 hip{0.0};    // hip position before the offset
  glm::dvec3 ankle{0.0};  // where the ankle must go
  double reach = 0.0;     // largest hip-ankle distance allowed
};

struct RootAdjustmentOptions {
  double window_frames = 6.0;  // Gaussian sigma, frames
  double tolerance = 1e-6;     // stop when no frame needs more than this (length units)
  double max_shift = 1e300;    // offsets are clamped to this length
  int max_iterations = 400;
};

struct RootAdjustment {
  std::vector<glm::dvec3> offsets;  // one per frame
  double max_violation = 0.0;       // largest shortfall left (length units)
  int iterations = 0;
};

// balls[f]: the constraints of frame f (empty: unconstrained).
RootAdjustment adjust_root(const std::vector<std::vector<ReachBall>>& balls,
                           const RootAdjustmentOptions& options);

}  // namespace mocap::motion::detail
