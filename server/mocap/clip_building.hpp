#pragma once
// Building fitted and looped clips from a loaded clip on behalf of `mocap fit|loop|sample|plot`:
// option parsing (--loop A:B|auto) and the library's rejections turned into UsageError.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "clip_loading.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/progress.hpp"

namespace mocap::cli {

// --loop: an explicit window "A:B" (0-based frames, inclusive) or "auto" (best window).
struct LoopRequest {
  bool automatic = true;
  std::size_t start_frame = 0;
  std::size_t end_frame = 0;
};

// UsageError naming --loop for anything but "auto" or two non-negative integers "A:B".
LoopRequest parse_loop_request(std::string_view text);

// fit_clip on clip.raw; the library's message (bad tolerance, 1-frame clip) as UsageError.
motion::FittedClip fit_loaded_clip(const LoadedClip& clip, double tolerance,
                                   const motion::ProgressCallback& progress = {});

// Per-curve tolerances of a loop from one world distance U: translations U units, angles
// U / (longest root-to-tip chain) radians, so no single angle error moves a tip by more than
// U. Not a world bound over the whole chain (errors of several joints can add up). Without U:
// the library defaults.
motion::LoopSettings loop_settings(const motion::Skeleton& skeleton,
                                   std::optional<double> tolerance);

// build_loop_clip on clip.raw; window outside the clip, too short, nothing loopable (with the
// best score) or bad tolerances become UsageError with the library's message. `progress` hears
// the window search (automatic requests) and then the uncounted stage "loop: building the loop".
motion::LoopClip build_loaded_loop(const LoadedClip& clip, const LoopRequest& request,
                                   const motion::LoopSettings& settings,
                                   const motion::ProgressCallback& progress = {});

}  // namespace mocap::cli
