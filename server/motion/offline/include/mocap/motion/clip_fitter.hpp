#pragma once
// Builder raw -> fitted: fits every channel of a clip with a quantized uniform cubic B-spline
// and tightens channels until FK of the quantized runtime form is within a world-space
// tolerance of FK of the raw pose, at every frame, for every bone tip and the root.
//
// Steps: unwrap angle channels; per-channel tolerances from lever arms; per channel the
// control point count and bit width with the fewest bits; then rounds of real FK at every
// frame, tightening the channels blamed at failing joints. See docs/splines.md.

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/progress.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct FitSettings {
  double tolerance = 0.01;            // world distance bound, ASF length units; > 0
  double fps = RawClip::kDefaultFps;  // only used by the AmcMotion overload
};

// Throws std::invalid_argument with a clear message for: tolerance <= 0 or non-finite, fps
// <= 0 or non-finite, a clip with fewer than 2 frames, a motion or clip that does not match
// the skeleton's channel layout, non-finite values. `progress` hears of every round (pass):
// "fit: encoding channels" (one unit per channel) and "fit: checking frames" (one per frame).
FittedClip fit_clip(const Skeleton& skeleton, const AmcMotion& motion, const FitSettings& settings,
                    const ProgressCallback& progress = {});

// The clip's own fps is used (settings.fps is ignored).
FittedClip fit_clip(const Skeleton& skeleton, const RawClip& clip, const FitSettings& settings,
                    const ProgressCallback& progress = {});

}  // namespace mocap::motion
