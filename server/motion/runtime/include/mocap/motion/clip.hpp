#pragma once
// One motion clip in every form it is played in: the raw frames, the fitted splines and the
// optional loop, with a record of where it came from and how it was built. Built by
// ClipBuilder (clip_builder.hpp), evaluated by ClipSampler (clip_sampler.hpp); never modified
// once built, so any thread may read it (mocapd shares it as shared_ptr<const Clip>).

#include <cstddef>
#include <optional>
#include <string>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_choice.hpp"
#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

// What a retarget did (RetargetResult, summed over the foot contacts).
struct RetargetSummary {
  double root_scale = 1.0;
  std::size_t contacts = 0;
  double max_slide_before = 0.0;  // largest foot slide of a contact, target units
  double max_slide_after = 0.0;
  std::size_t unreachable_frames = 0;
};

// Where a clip came from and how it was built.
struct ClipOrigin {
  std::string skeleton_file;    // path as given, or "<demo>"
  std::string motion_file;      // path as given, or "<demo>"
  double fps = 0.0;             // frames per second of the raw motion
  std::string retarget_target;  // ASF the motion was retargeted onto; empty: not retargeted
  std::optional<RetargetSummary> retarget;  // set when retargeted
  std::optional<double> fit_tolerance;      // world distance of the fit; none: not fitted
  LoopChoice loop;                          // what loop was asked for
};

// RMS and max over frames and channels of fit minus raw, channel units (angles wrapped).
struct FitErrors {
  double rms = 0.0;
  double max = 0.0;
};

struct Clip {
  std::string name;
  AsfSkeleton asf;  // values exactly as in the file (after any retarget: the target's)
  Skeleton skeleton;
  RawClip raw;
  std::optional<FittedClip> fitted;
  FitErrors fit_errors;  // zero unless fitted
  std::optional<LoopClip> loop;
  std::string loop_unavailable;  // why `loop` is empty: the loop choice or the builder's reason
  ClipOrigin origin;
};

}  // namespace mocap::motion
