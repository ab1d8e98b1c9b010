#pragma once
// Building a motion::Clip (clip.hpp) from a source description: read the ASF and AMC files, or
// a BVH file (or make the embedded demo), optionally retarget onto another skeleton, then fit and
// loop as asked. Offline work (fitting and looping take time); what is built is recorded in
// Clip::origin.
//
// Errors are the library's own exceptions, unchanged (ParseError naming file:line:column,
// std::invalid_argument from RawClip and fit_clip), except a failed retarget, which is a
// RetargetError, so that each caller can word it.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/progress.hpp"
#include "mocap/motion/retarget.hpp"

namespace mocap::motion {

// The target skeleton could not be read, or the motion could not be retargeted onto it;
// what() is the reason (the reader's or retarget's message).
class RetargetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ClipSource {
  std::string name;
  // Both empty: the embedded demo, the synthetic skeleton running for `demo_strides` strides.
  // A motion_file ending in .bvh (is_bvh_path) carries its own skeleton and frame rate: the
  // skeleton_file is not read, and `fps` gives way to the file's Frame Time.
  std::filesystem::path skeleton_file;
  std::filesystem::path motion_file;
  int demo_strides = 4;
  double fps = 120.0;
  AsfReadOptions skeleton_limits{};       // for the skeleton and the retarget target
  std::filesystem::path retarget_target;  // empty: the motion plays on its own skeleton
  RetargetOptions retarget{};             // its fps is replaced by `fps`
};

struct FitChoice {
  double tolerance = 0.01;  // world distance, ASF length units
  // A one-frame clip has nothing to fit between frames: true fits that frame held for one
  // frame period (a constant spline), false lets fit_clip refuse it.
  bool hold_single_frame = false;
};

struct LoopBuild {
  LoopChoice choice;
  LoopSettings settings{};
  // true: a loop that cannot be built throws (std::invalid_argument, or std::runtime_error when
  // no window scores well enough); false: the clip keeps no loop and Clip::loop_unavailable says
  // why.
  bool required = false;
};

struct ClipRecipe {
  ClipSource source;
  std::optional<FitChoice> fit;  // none: raw only
  LoopBuild loop;
};

class ClipBuilder {
 public:
  explicit ClipBuilder(ClipRecipe recipe) : recipe_(std::move(recipe)) {}

  // Every stage of the recipe. `progress` hears the retarget, the fit and the loop search.
  Clip build(const ProgressCallback& progress = {}) const;

  // The raw form of a motion already in memory (for callers that read or retarget it
  // themselves); `origin` is recorded as given, with its fps used for the raw clip.
  static Clip from_motion(std::string name, AsfSkeleton asf, const AmcMotion& motion,
                          ClipOrigin origin);
  // Adds the fitted form and its error figures (Clip::fit_errors).
  static void add_fit(Clip& clip, const FitChoice& fit, const ProgressCallback& progress = {});
  // Adds the loop (or, when not required, the reason there is none). `progress` hears the window
  // search, then the uncounted stage "loop: building the loop".
  static void add_loop(Clip& clip, const LoopBuild& loop, const ProgressCallback& progress = {});
  // add_loop for `clip` retargeted from `source` (docs/retargeting.md "Loops"): an automatic
  // choice keeps the source's cycle, searching the retargeted motion only among windows as long
  // as the source's own, so the period stays and the stride is the source's scaled by the root.
  // Where the source has no recorded window, or none of that length closes on the retargeted
  // motion, the search takes every window as add_loop does.
  static void add_retargeted_loop(Clip& clip, const Clip& source, const LoopBuild& loop,
                                  const ProgressCallback& progress = {});

 private:
  ClipRecipe recipe_;
};

}  // namespace mocap::motion
