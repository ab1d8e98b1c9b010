#pragma once
// Where a loop-mode pose comes from in the recording, from what the protocol gives.
//
// The protocol says how long a cycle is (CLIPS loop_period_s), how it moves on (loop_stride,
// loop_yaw_per_cycle_rad, SPEC 4.4) and how many raw frames there are, but not which raw
// frames the cycle was cut from. mocapd builds cycle 0 in the recording's own world frame
// (it starts at the first frame of the window with that frame's root placement), so the
// window's first frame A is the one where raw frames A + m match the loop at times m / fps,
// m frames into cycle 0. The viewer compares the loop with the raw frames at a few phases
// in the middle third of the cycle (away from the cross-fade at the seam) for every candidate
// A and takes the best. Loop time t is then cycle k = floor(t / T) at phase u = t - kT, and
// its source is the raw frame at A / fps + u, moved rigidly onto cycle k:
//   x' = p(kT) + Ry(k psi) (x - p(0)),   rotation' = Ry(k psi) rotation.

#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "pose_source.hpp"

namespace mocap::viewer {

struct LoopPhase {
  long cycle = 0;
  double phase_s = 0.0;  // in [0, period)
};
LoopPhase loop_phase(double time_s, double period_s);

// Frames into cycle 0 at which the loop is compared with the recording (its middle third).
std::vector<int> loop_match_phase_frames(int cycle_frames);

struct LoopSourceEstimate {
  int start_frame = 0;  // A
  double rms = 0.0;     // RMS world distance of the best match, clip length units
};

// raw_frames[f][p]: point p (root origin, then every tip) at raw frame f; loop_points[j][p] the
// same points of the loop at phase_frames[j] / fps into cycle 0. Candidates A run over every
// frame with A + cycle_frames inside the clip. Throws std::invalid_argument when there is none.
LoopSourceEstimate estimate_loop_start_frame(
    const std::vector<std::vector<glm::dvec3>>& raw_frames, std::span<const int> phase_frames,
    const std::vector<std::vector<glm::dvec3>>& loop_points, int cycle_frames);

// The raw pose of the source frame moved onto cycle `cycle`: `loop_origin` is the loop's root
// at time 0, `cycle_origin` its root at cycle * period.
PoseFrame move_onto_cycle(const PoseFrame& raw, const glm::dvec3& loop_origin,
                          const glm::dvec3& cycle_origin, long cycle, double yaw_per_cycle_rad);

}  // namespace mocap::viewer
