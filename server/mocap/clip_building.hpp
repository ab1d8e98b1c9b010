#pragma once
// Adding the fitted and looped forms to a loaded motion::Clip (motion::ClipBuilder) on behalf
// of `mocap fit|loop|sample|plot`: option parsing (--loop A:B|auto) and the library's
// rejections turned into UsageError.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "clip_loading.hpp"
#include "mocap/motion/clip.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/progress.hpp"

namespace mocap::cli {

// --loop: an explicit window "A:B" (0-based frames, inclusive), "auto" (the best window holding
// the clip's action, loop_action.hpp) or "auto-any" (the best window of all).
struct LoopRequest {
  bool automatic = true;
  bool any_window = false;  // automatic only: "auto-any"
  std::size_t start_frame = 0;
  std::size_t end_frame = 0;

  motion::LoopChoice choice() const noexcept;
};

// UsageError naming --loop for anything but "auto", "auto-any" or two non-negative integers
// "A:B".
LoopRequest parse_loop_request(std::string_view text);

// ClipBuilder::add_fit; the library's message (bad tolerance, 1-frame clip) as UsageError
// naming the clip's motion file.
void add_fit(motion::Clip& clip, double tolerance, const motion::ProgressCallback& progress = {});

// ClipBuilder::add_loop (required); window outside the clip, too short, nothing loopable (with
// the best score) or bad tolerances become UsageError with the library's message. `progress`
// hears the window search (automatic requests) and then the uncounted stage "loop: building the
// loop". A clip retargeted from `retargeted_from` keeps its cycle as mocapd's does
// (ClipBuilder::add_retargeted_loop).
void add_loop(motion::Clip& clip, const LoopRequest& request, const motion::LoopSettings& settings,
              const motion::ProgressCallback& progress = {},
              const motion::Clip* retargeted_from = nullptr);

// A loop built, but not quite as asked (an action filling the clip, an explicit window missing
// it; LoopReport::warning): "warning: FILE: ..." on stderr, never silently. Callers print it
// after their progress line is finished.
void print_loop_warning(const std::string& motion_file, const motion::LoopReport& report);

// The fitted form alone (add_fit on a copy of the clip).
motion::FittedClip fit_loaded_clip(const motion::Clip& clip, double tolerance,
                                   const motion::ProgressCallback& progress = {});

// Per-curve tolerances of a loop from one world distance U: translations U units, angles
// U / (longest root-to-tip chain) radians, so no single angle error moves a tip by more than
// U. Not a world bound over the whole chain (errors of several joints can add up). Without U:
// the library defaults.
motion::LoopSettings loop_settings(const motion::Skeleton& skeleton,
                                   std::optional<double> tolerance);

// The loop alone (add_loop on a copy of the clip).
motion::LoopClip build_loaded_loop(const motion::Clip& clip, const LoopRequest& request,
                                   const motion::LoopSettings& settings,
                                   const motion::ProgressCallback& progress = {});

}  // namespace mocap::cli
