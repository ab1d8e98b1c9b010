#pragma once
// Where a loop-mode pose comes from in the recording, from the clip's CLIPS loop window
// (SPEC 5.5, LoopSourceWindow in pose_source.hpp).
//
// mocapd builds cycle 0 in the recording's own world frame: it starts at the window's first
// frame with that frame's root placement. Loop time t is cycle k = floor(t / T) at phase
// u = t - kT; while u is within the recorded part of the cycle, its source is the raw frame at
// first_frame / fps + u, moved rigidly onto cycle k:
//   x' = p(kT) + Ry(k psi) (x - p(0)),   rotation' = Ry(k psi) rotation.
// The rest of a cycle closed by a synthesised transition has no source frame.

#include <optional>

#include <glm/glm.hpp>

#include "pose_source.hpp"

namespace mocap::viewer {

struct LoopPhase {
  long cycle = 0;
  double phase_s = 0.0;  // in [0, period)
};
LoopPhase loop_phase(double time_s, double period_s);

// Raw clip time of the source frame at cycle phase `phase_s`, or nullopt when the phase is in
// the synthesised transition (or fps is not positive).
std::optional<double> loop_source_time(const LoopSourceWindow& window, double fps, double phase_s);
// The raw frame nearest that time (for the HUD and the timeline).
std::optional<int> loop_source_frame(const LoopSourceWindow& window, double fps, double phase_s);

// The raw pose of the source frame moved onto cycle `cycle`: `loop_origin` is the loop's root
// at time 0, `cycle_origin` its root at cycle * period.
PoseFrame move_onto_cycle(const PoseFrame& raw, const glm::dvec3& loop_origin,
                          const glm::dvec3& cycle_origin, long cycle, double yaw_per_cycle_rad);

}  // namespace mocap::viewer
