#include "retarget_clip.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "command.hpp"
#include "json_writer.hpp"

namespace mocap::cli {

RetargetedClip retarget_loaded_clip(const LoadedClip& source, LoadedSkeleton target, double fps,
                                    bool correct, bool relax_limits,
                                    const motion::ProgressCallback& progress) {
  motion::RetargetOptions options;
  options.fps = fps;
  options.correct = correct;
  options.ik.relax_limits = relax_limits;
  motion::RetargetResult result;
  try {
    result = motion::retarget(source.skeleton.asf, source.amc, target.asf, options, progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError("cannot retarget " + source.motion_source + " from " + source.skeleton.source +
                     " to " + target.source + ": " + e.what());
  }
  RetargetedClip out{
      LoadedClip{std::move(target), source.motion_source + " (retargeted)", result.motion, nullptr},
      std::move(result)};
  try {
    out.clip.raw =
        std::make_unique<motion::RawClip>(*out.clip.skeleton.skeleton, out.clip.amc, fps);
  } catch (const std::invalid_argument& e) {
    throw UsageError(out.clip.motion_source + ": unusable motion: " + e.what());
  }
  return out;
}

LoadedSkeleton leg_scaled_skeleton(const LoadedSkeleton& source, double factor) {
  if (!std::isfinite(factor) || factor <= 0.0)
    throw UsageError("--leg-scale must be a positive factor, got " + format_double(factor));
  LoadedSkeleton scaled{source.source + " legs x" + format_double(factor), {}, nullptr};
  try {
    scaled.asf = motion::scale_leg_lengths(source.asf, factor, factor);
    scaled.skeleton = std::make_unique<motion::Skeleton>(scaled.asf);
  } catch (const std::invalid_argument& e) {
    throw UsageError(source.source + ": cannot scale the legs: " + e.what());
  }
  return scaled;
}

}  // namespace mocap::cli
