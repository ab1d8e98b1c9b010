#include "retarget_clip.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "command.hpp"
#include "json_writer.hpp"

namespace mocap::cli {

RetargetedClip retarget_loaded_clip(const LoadedMotion& source, const LoadedSkeleton& target,
                                    double fps, bool correct, bool relax_limits,
                                    const motion::ProgressCallback& progress,
                                    bool floor_constraint) {
  motion::RetargetOptions options;
  options.fps = fps;
  options.correct = correct;
  options.ik.relax_limits = relax_limits;
  options.floor_constraint = floor_constraint;
  motion::RetargetResult result;
  const motion::ClipOrigin& from = source.clip.origin;
  try {
    result = motion::retarget(source.clip.asf, source.amc, target.asf, options, progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError("cannot retarget " + from.motion_file + " from " + from.skeleton_file +
                     " to " + target.source + ": " + e.what());
  }
  motion::ClipOrigin origin;
  origin.skeleton_file = target.source;
  origin.motion_file = from.motion_file + " (retargeted)";
  origin.fps = fps;
  origin.retarget_target = target.source;
  motion::Clip clip = make_clip(target.asf, result.motion, std::move(origin));
  return RetargetedClip{std::move(clip), std::move(result)};
}

LoadedSkeleton leg_scaled_skeleton(const motion::Clip& source, double factor) {
  if (!std::isfinite(factor) || factor <= 0.0)
    throw UsageError("--leg-scale must be a positive factor, got " + format_double(factor));
  const std::string& file = source.origin.skeleton_file;
  LoadedSkeleton scaled{file + " legs x" + format_double(factor), {}, nullptr};
  try {
    scaled.asf = motion::scale_leg_lengths(source.asf, factor, factor);
    scaled.skeleton = std::make_unique<motion::Skeleton>(scaled.asf);
  } catch (const std::invalid_argument& e) {
    throw UsageError(file + ": cannot scale the legs: " + e.what());
  }
  return scaled;
}

}  // namespace mocap::cli
