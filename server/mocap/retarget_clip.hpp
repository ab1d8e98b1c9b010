#pragma once
// Retargeting a loaded clip onto another skeleton (motion/retarget.hpp), shared by
// `mocap retarget` and `mocap sample --retarget`.

#include <string>

#include "clip_loading.hpp"
#include "mocap/motion/retarget.hpp"

namespace mocap::cli {

struct RetargetedClip {
  motion::Clip clip;  // the target skeleton with the corrected motion (result.motion), raw form
  motion::RetargetResult result;
};

// Throws UsageError naming both files when the skeletons do not match or the legs are
// degenerate.
RetargetedClip retarget_loaded_clip(const LoadedMotion& source, const LoadedSkeleton& target,
                                    double fps, bool correct = true, bool relax_limits = false,
                                    const motion::ProgressCallback& progress = {},
                                    bool floor_constraint = false);

// The source skeleton with both femurs and tibias scaled by `factor`, named "<source> legs xF".
LoadedSkeleton leg_scaled_skeleton(const motion::Clip& source, double factor);

}  // namespace mocap::cli
