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
#include <functional>
#include <string>

#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/progress.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

// Narrower cross-fades turn the seam mismatch into a velocity step; below this many frames
// build_loop_clip spreads the mismatch over the cycle instead.
inline constexpr std::size_t kMinSeamBlendFrames = 24;

struct LoopWindow {
  std::size_t start_frame = 0;  // A
  std::size_t end_frame = 0;    // B: the pose that should equal A (window inclusive)
  double score = 0.0;           // see above; lower is better
  bool calm_seam = false;       // find_loop_window: A and B pass the calm-seam test
  // The clip's action (loop_action.hpp), when choose_loop_window looked for one and found it.
  bool has_action = false;
  std::size_t action_first = 0;  // inclusive frames
  std::size_t action_last = 0;
  // A problem for whoever uses the loop (logged as a warning): what the window could not do
  // as asked. Empty: none.
  std::string warning{};
  // Worth knowing but no problem (logged at info): how the window was found, e.g. that a
  // cyclic motion is all action so every window was searched. Empty: nothing to say.
  std::string note{};
  // Set when the window is a synthesised cycle (loop_transition.hpp), copied to the report.
  LoopTransitionReport transition{};
  // A synthesised cycle is measured against the clip it came from: that clip's median
  // frame-to-frame changes (SeamJump::raw_median), when > 0.
  double median_position = 0.0;
  double median_velocity = 0.0;
  double median_acceleration = 0.0;
};

// Which windows A:B a search may take (find_loop_window); empty: every one.
using LoopWindowFilter = std::function<bool(std::size_t start_frame, std::size_t end_frame)>;

struct LoopSearchOptions {
  double min_cycle_seconds = 0.5;  // shortest window B - A, seconds
  double max_cycle_seconds = 0.0;  // longest; 0: the whole clip
  double velocity_weight = 0.1;    // seconds; weight of the velocity term
  double max_score = 2.0;          // find_loop_window fails above this (length units)
  // Half-width of the cross-fade around the seam (loop_seam.hpp), seconds; build_loop_clip
  // narrows it where the clip ends and spreads the mismatch instead when under
  // kMinSeamBlendFrames.
  double seam_blend_seconds = 0.25;
  // Calm seams: of the best-scoring windows the automatic search takes the first whose
  // predicted seam (the cross-fade of the raw frames) changes in position, velocity and
  // acceleration by at most 0.6 of the clip's median frame-to-frame change (see LoopReport's
  // SeamJump), else at most 0.7, ... up to this fraction; when none does, the best score.
  // 0: score only.
  double calm_seam_fraction = 1.0;
};

// Score of an explicit window. Throws std::invalid_argument when the window lies outside the
// clip, is reversed, or is shorter than min_cycle_seconds (or than 12 frames, which the seam
// spreading needs), naming the frames; or the clip does not match the skeleton.
LoopWindow score_loop_window(const Skeleton& skeleton, const RawClip& clip, std::size_t start_frame,
                             std::size_t end_frame, const LoopSearchOptions& options = {});

// Best window over all A < B with min <= (B - A) / fps <= max (and calm seams, see above). Throws
// std::invalid_argument for bad options or a clip shorter than the minimum cycle, and
// std::runtime_error naming the best window and score when even the best score exceeds max_score.
// `progress` hears "loop search: scoring windows" (one unit per start frame A) and then "loop
// search: checking seams" (one per candidate window).
LoopWindow find_loop_window(const Skeleton& skeleton, const RawClip& clip,
                            const LoopSearchOptions& options = {},
                            const ProgressCallback& progress = {});
// The same over the windows `accept` takes; the error's best window is the best of those (and
// says "no window accepted" when it takes none).
LoopWindow find_loop_window(const Skeleton& skeleton, const RawClip& clip,
                            const LoopSearchOptions& options, const ProgressCallback& progress,
                            const LoopWindowFilter& accept);

}  // namespace mocap::motion
