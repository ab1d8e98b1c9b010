#pragma once
// The action of a clip and the loop windows that show it (docs/looping.md, "Action-aware
// windows"). A kick, a punch or a jump is a short burst of fast motion between two stances;
// the window that closes best is then the stance, where nothing moves. The action-aware search
// only takes windows that hold the action.
//
// End-effector speed: per frame, the largest speed of an end effector (the tip of every bone
// without children: toes, fingers, thumbs, head), each point taken in the root's heading frame
// (root horizontal position removed, rotated by minus the heading; height kept, so a jump
// counts), by central differences, averaged over `smoothing_seconds` against marker noise. The
// body's travel and turning do not count, what the limbs do does.
//
// The action is the span from the first to the last frame whose speed exceeds
// `speed_fraction` of the clip's peak speed. The frames before it are the stance before, the
// frames after it the stance after.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "mocap/motion/loop_choice.hpp"
#include "mocap/motion/loop_search.hpp"
#include "mocap/motion/progress.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct LoopActionOptions {
  double speed_fraction = 0.25;     // of the peak speed: where the action starts and ends
  double smoothing_seconds = 0.05;  // moving average of the per-frame speed
  // Below this peak speed (body sizes per second; a body size is the mean distance of the bone
  // tips from the root, ~45 cm on CMU) the clip has no detectable action: a T-pose, a held or
  // barely swaying stance.
  double min_peak_body_sizes_per_second = 1.0;
  // A stance shorter than this on both sides: the action fills the clip (a run, a walk).
  double min_stance_seconds = 0.25;
  // When no window holding the whole action closes, a window whose own peak speed reaches this
  // fraction of the clip's peak still shows the action (a motion that repeats within it).
  double repeat_fraction = 0.9;
};

struct LoopAction {
  std::size_t first_frame = 0;  // inclusive
  std::size_t last_frame = 0;   // inclusive
  std::size_t peak_frame = 0;
  double peak_speed = 0.0;    // length units / s (smoothed)
  double threshold = 0.0;     // length units / s: speed_fraction * peak_speed
  std::string peak_bone;      // the end effector moving fastest at the peak
  double body_size = 0.0;     // length units
  std::vector<double> speed;  // per frame, length units / s (smoothed)
  std::size_t stance_before_frames() const noexcept { return first_frame; }
  std::size_t stance_after_frames() const noexcept { return speed.size() - 1 - last_frame; }
};

// choose_loop_window's error when the clip has an action but no window showing it closes:
// what() names the action and the best windows; action() is what was found, so a caller can
// synthesise a transition instead (loop_transition.hpp).
class ActionNotLoopableError : public std::runtime_error {
 public:
  ActionNotLoopableError(const std::string& what, LoopAction action)
      : std::runtime_error(what), action_(std::move(action)) {}
  const LoopAction& action() const noexcept { return action_; }

 private:
  LoopAction action_;
};

// Per-frame end-effector speed (see above), unsmoothed when smoothing_seconds is 0.
std::vector<double> end_effector_speed(const Skeleton& skeleton, const RawClip& clip,
                                       double smoothing_seconds);

// Throws std::invalid_argument for bad options, a clip that does not match the skeleton or has
// fewer than 3 frames, and std::runtime_error ("no detectable action: ...", naming the peak
// speed, where, and the floor) when the peak is under the floor.
LoopAction detect_loop_action(const Skeleton& skeleton, const RawClip& clip,
                              const LoopActionOptions& options = {});

// The loop window a LoopChoice asks for, with the action recorded in it (LoopWindow::action_*,
// warning, note) when one is found:
// - automatic: detect_loop_action (its error when there is none). An action with less than
//   min_stance_seconds of stance on both sides fills the clip (a cyclic motion): every window
//   is searched and the window says so in its note (no warning: every cycle holds the action;
//   find_loop_window's error when none closes). Otherwise only windows A <= first,
//   B >= last are searched; when none closes (find_loop_window's max_score), windows whose
//   own peak speed reaches repeat_fraction of the clip's (with a warning); when none of those
//   closes either, ActionNotLoopableError naming the action, the best window holding it and
//   its score. A max_cycle_seconds shorter than the action is std::invalid_argument.
// - automatic_any: find_loop_window over every window (the action is not looked for).
// - window: the explicit window (score_loop_window); when an action is detected and the
//   window does not hold it, the warning names both.
// `off` is std::invalid_argument.
LoopWindow choose_loop_window(const Skeleton& skeleton, const RawClip& clip,
                              const LoopChoice& choice, const LoopSearchOptions& search = {},
                              const LoopActionOptions& action = {},
                              const ProgressCallback& progress = {});

}  // namespace mocap::motion
