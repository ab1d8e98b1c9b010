#pragma once
// Building a LoopClip (loop_clip.hpp) from one cycle window of a raw clip: the settings and
// build_loop_clip. Offline: it searches, cross-fades the seam and fits periodic splines.

#include <cstddef>

#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/loop_seam.hpp"
#include "mocap/motion/loop_search.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct LoopSettings {
  double angle_tolerance = 0.05;    // per-channel fit tolerance of angles, degrees
  double length_tolerance = 0.002;  // per-channel fit tolerance of translations, ASF units
  LoopSearchOptions search{};       // window scoring, the automatic search and the seam blend
};

// Builds the loop over an explicit window (its score is recomputed). Throws
// std::invalid_argument for a window outside the clip, reversed, or shorter than the minimum
// (see score_loop_window), a clip that does not match the skeleton, or bad tolerances.
LoopClip build_loop_clip(const Skeleton& skeleton, const RawClip& clip, const LoopWindow& window,
                         const LoopSettings& settings = {});
LoopClip build_loop_clip(const Skeleton& skeleton, const RawClip& clip, std::size_t start_frame,
                         std::size_t end_frame, const LoopSettings& settings = {});
// Window from find_loop_window(skeleton, clip, settings.search).
LoopClip build_loop_clip(const Skeleton& skeleton, const RawClip& clip,
                         const LoopSettings& settings);

}  // namespace mocap::motion
