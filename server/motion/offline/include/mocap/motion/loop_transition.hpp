#pragma once
// Cycles for motions that are not cyclic (docs/looping.md, "Synthesised transitions"): the
// action with some stance before and after it, closed by a transition from the stance after
// the action back to the stance before it.
//
// - Kept: clip frames [kept_first, kept_last], the action and keep_stance_seconds of stance
//   on each side (moved into the stances until a foot is planted at both ends; where the end
//   frame changes more than the clip's median, the calmest frame within half a second more
//   of stance, or within the keep margin, where a foot stands still), as recorded
//   but for a vertical shift that puts the pivot (below) at one height in both stances: the
//   stance standing higher is lowered onto the other as far as no foot goes under the clip's
//   lowest foot point, the lower one raised by the rest, the shift going from the one to the
//   other by a smoothstep over the pivot's longest swing in the kept frames (over the action
//   when it never leaves the floor).
// - The cycle's step G (a yaw about +Y and a horizontal shift) carries the stance before onto
//   the stance after through the pivot foot, a foot planted at both ends: its pinned point and
//   its heading at kept_first, moved by G, are those at kept_last. So the pivot stays planted
//   and the loop travels on by G per cycle (a kick that steps forward and turns walks on and
//   turns; one done on the spot stays).
// - Transition frames k = 0..m, from frame kept_last (k = 0) to frame kept_first moved by G
//   (k = m): two streams, the recording running on after kept_last and the recording leading
//   into kept_first (moved by G), time-aligned by dynamic time warping of their poses in the
//   heading frame, blended with the quintic smoothstep w(k/m): every bone's local rotation by
//   slerp, mapped back to its dofs by least squares from the blended values (fit_dof_angles),
//   the root by heading, swing (slerp), height and position.
// - Feet: the pivot foot is pinned in 3D where it stands (at the stances' common height) by
//   two-bone IK (two_bone_ik.hpp) at every transition frame; the other foot, when its place in the
//   two stances differs, steps along a lifted arc from where it stands after the action to where it
//   stands before it (moved by G), pinned at both ends of the step.
// - The result, three cycles of it, is an AmcMotion the loop builder fits periodically over
//   the middle cycle; the seam is inside recorded motion, so it is C2 like every other loop.

#include <cstddef>
#include <string>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/loop_action.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct LoopTransitionOptions {
  // Of stance kept on each side of the action (less where the frames there are busy, above).
  double keep_stance_seconds = 0.25;
  // Transition length: min_seconds plus seconds_per_leg_length for each leg length the
  // stepping foot travels, at most max_seconds. Longer than long_seconds counts as long.
  double min_seconds = 0.6;
  double seconds_per_leg_length = 0.5;
  double max_seconds = 1.6;
  double long_seconds = 1.0;
  double step_height = 0.08;  // lift of the stepping foot, leg lengths
  // A foot whose place in the two stances differs by less than this (leg lengths) is pinned
  // through the transition (moved from one place to the other) instead of stepping.
  double step_below = 0.02;
};

struct LoopTransition {
  AmcMotion motion;  // three cycles and one frame: the loop window is [cycle, 2 * cycle]
  std::size_t cycle_frames = 0;
  std::size_t kept_first = 0;  // clip frames kept as recorded
  std::size_t kept_last = 0;
  std::size_t transition_frames = 0;  // m; the cycle plays it from (kept_last - kept_first)
  int pivot_foot = 0;                 // 0 left, 1 right (foot_contacts.hpp)
  bool stepped = false;               // the other foot stepped
  double step_length = 0.0;           // length units, horizontal
  double pivot_slide = 0.0;           // units: largest 3D move of the pivot's pin from its hold
  double yaw_per_cycle = 0.0;         // radians: G's yaw
};

// Throws std::invalid_argument when the skeleton has no legs (leg_bone_names) or the clip does
// not match it, std::runtime_error naming the frames when no foot is planted in both stances.
LoopTransition synthesize_loop_transition(const AsfSkeleton& asf, const Skeleton& skeleton,
                                          const RawClip& clip, const LoopAction& action,
                                          const LoopTransitionOptions& options = {});

// The loop of synthesize_loop_transition's cycle (build_loop_clip over its middle cycle), its
// report in clip terms: start and end frames are the kept frames, `transition` says what was
// synthesised, the action is recorded, and the warning says that the cycle closes through a
// synthesised transition (and that it is long, when it is), after `why` (what no recorded
// window could do).
LoopClip build_transition_loop(const AsfSkeleton& asf, const Skeleton& skeleton,
                               const RawClip& clip, const LoopAction& action,
                               const LoopSettings& settings, const std::string& why = {},
                               const LoopTransitionOptions& options = {});

}  // namespace mocap::motion
