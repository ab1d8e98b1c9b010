#pragma once
// Finding a cycle window A..B in a clip, scored as in motion-graph transition search: how far
// the pose at B is from the pose at A once the root's horizontal position and heading are
// removed, plus how far their velocities are apart.
//
// Features per frame: the root origin and every bone tip in the root's heading frame (root
// horizontal position subtracted, rotated by minus the yaw about +Y; height kept), and their
// velocities (central differences, units per second). score(A, B) =
//   sqrt( mean_j |p_j(A) - p_j(B)|^2 + w^2 mean_j |v_j(A) - v_j(B)|^2 )
// in ASF length units, w = LoopSearchOptions::velocity_weight seconds.

#include <cstddef>

#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct LoopWindow {
  std::size_t start_frame = 0;  // A
  std::size_t end_frame = 0;    // B: the pose that should equal A (window inclusive)
  double score = 0.0;           // see above; lower is better
};

struct LoopSearchOptions {
  double min_cycle_seconds = 0.5;  // shortest window B - A, seconds
  double max_cycle_seconds = 0.0;  // longest; 0: the whole clip
  double velocity_weight = 0.1;    // seconds; weight of the velocity term
  double max_score = 2.0;          // find_loop_window fails above this (length units)
};

// Score of an explicit window. Throws std::invalid_argument when the window lies outside the
// clip, is reversed, or is shorter than min_cycle_seconds (or than 12 frames, which the seam
// spreading needs), naming the frames; or the clip does not match the skeleton.
LoopWindow score_loop_window(const Skeleton& skeleton, const RawClip& clip, std::size_t start_frame,
                             std::size_t end_frame, const LoopSearchOptions& options = {});

// Best window over all A < B with min <= (B - A) / fps <= max. Throws std::invalid_argument
// for bad options or a clip shorter than the minimum cycle, and std::runtime_error naming the
// best window and score when even the best score exceeds max_score.
LoopWindow find_loop_window(const Skeleton& skeleton, const RawClip& clip,
                            const LoopSearchOptions& options = {});

}  // namespace mocap::motion
