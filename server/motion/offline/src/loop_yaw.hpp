#pragma once
// Net yaw per cycle of a loop window A..B: the turn that carries one cycle of the recording
// onto the next (docs/looping.md, "Net yaw per cycle").
//
// The heading at A and at B alone is a poor estimate: the pelvis yaws by +-10 degrees within
// a stride and drifts by a few degrees per cycle while the runner goes straight (09_06: 8.8
// degrees between frames 23 and 112, the path turns by 1). So, over the frame pairs (f, f + n)
// with f within half a cycle of A (n = B - A):
// - path yaw: the rotation that best carries the root's horizontal path over the f onto its
//   path over the f + n (planar least squares, centred), i.e. how much the path bends;
// - heading yaw: the mean of heading(f + n) - heading(f).
// A motion that travels follows its path, one in place its heading: the path yaw's weight goes
// from 0 to 1 (smoothstep) as the root's travel over the pairs' span grows from 0.75 to 1.5
// body sizes (mean distance of the bone tips from the root; about 45 cm on CMU).
// When the window is nearly the whole clip (fewer than n / 4 such pairs), the path yaw comes
// from the window's first half cycle carried onto its second, doubled.

#include <cstddef>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace mocap::motion::detail {

struct CycleYaw {
  double yaw = 0.0;          // radians: what the loop turns by per cycle
  double path_yaw = 0.0;     // radians
  double heading_yaw = 0.0;  // radians
  double path_weight = 0.0;  // in [0, 1]
};

// Mean distance of the bone tips from the root; joints[f] is the root origin then every tip.
double body_size(std::span<const std::vector<glm::dvec3>> joints) noexcept;

// roots: world root origin per frame; heading: unwrapped heading per frame (radians); body_size
// in length units (> 0). Requires start_frame < end_frame < roots.size() == heading.size().
CycleYaw estimate_cycle_yaw(std::span<const glm::dvec3> roots, std::span<const double> heading,
                            double body_size, std::size_t start_frame,
                            std::size_t end_frame) noexcept;

}  // namespace mocap::motion::detail
