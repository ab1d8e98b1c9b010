#include "clip_loading.hpp"

#include <cmath>
#include <stdexcept>

#include "command.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::cli {

namespace {

// Whole number of strides, so the demo loops without a jump in pose.
constexpr int kDemoStrides = 5;

LoadedSkeleton make_loaded_skeleton(std::string source, motion::AsfSkeleton asf) {
  LoadedSkeleton loaded{std::move(source), std::move(asf), nullptr};
  try {
    loaded.skeleton = std::make_unique<motion::Skeleton>(loaded.asf);
  } catch (const std::invalid_argument& e) {
    throw UsageError(loaded.source + ": unusable skeleton: " + e.what());
  }
  return loaded;
}

LoadedClip make_loaded_clip(LoadedSkeleton skeleton, std::string motion_source,
                            motion::AmcMotion amc, double fps) {
  LoadedClip clip{std::move(skeleton), std::move(motion_source), std::move(amc), nullptr};
  try {
    clip.raw = std::make_unique<motion::RawClip>(*clip.skeleton.skeleton, clip.amc, fps);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.motion_source + ": unusable motion: " + e.what());
  }
  return clip;
}

}  // namespace

void check_fps(double fps) {
  if (!std::isfinite(fps) || fps <= 0.0 || fps > 100000.0)
    throw UsageError("--fps must be a positive frame rate (at most 100000), got " +
                     std::to_string(fps));
}

LoadedSkeleton load_skeleton(const std::filesystem::path& asf_path) {
  return make_loaded_skeleton(asf_path.string(), motion::read_asf_file(asf_path));
}

LoadedClip load_clip(const std::filesystem::path& asf_path, const std::filesystem::path& amc_path,
                     double fps) {
  check_fps(fps);
  LoadedSkeleton skeleton = load_skeleton(asf_path);
  motion::AmcMotion amc = motion::read_amc_file(amc_path, skeleton.asf);
  return make_loaded_clip(std::move(skeleton), amc_path.string(), std::move(amc), fps);
}

LoadedClip demo_clip(double fps) {
  check_fps(fps);
  LoadedSkeleton skeleton = make_loaded_skeleton("<demo>", motion::make_synthetic_skeleton());
  const double seconds = kDemoStrides * motion::synth_stride_seconds(motion::SynthKind::run);
  motion::AmcMotion amc =
      motion::make_synthetic_motion(skeleton.asf, motion::SynthKind::run, seconds, fps);
  return make_loaded_clip(std::move(skeleton), "<demo>", std::move(amc), fps);
}

}  // namespace mocap::cli
