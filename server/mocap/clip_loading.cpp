#include "clip_loading.hpp"

#include <cmath>
#include <stdexcept>

#include "command.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_builder.hpp"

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

motion::ClipOrigin file_origin(const std::filesystem::path& asf_path,
                               const std::filesystem::path& amc_path, double fps) {
  motion::ClipOrigin origin;
  origin.skeleton_file = asf_path.string();
  origin.motion_file = amc_path.string();
  origin.fps = fps;
  return origin;
}

}  // namespace

void check_fps(double fps) {
  if (!std::isfinite(fps) || fps <= 0.0 || fps > 100000.0)
    throw UsageError("--fps must be a positive frame rate (at most 100000), got " +
                     std::to_string(fps));
}

motion::Clip make_clip(const motion::AsfSkeleton& asf, const motion::AmcMotion& amc,
                       motion::ClipOrigin origin) {
  make_loaded_skeleton(origin.skeleton_file, asf);  // the skeleton's own error first
  const std::string motion_source = origin.motion_file;
  try {
    return motion::ClipBuilder::from_motion(motion_source, asf, amc, std::move(origin));
  } catch (const std::invalid_argument& e) {
    throw UsageError(motion_source + ": unusable motion: " + e.what());
  }
}

LoadedSkeleton load_skeleton(const std::filesystem::path& asf_path) {
  return make_loaded_skeleton(asf_path.string(), motion::read_asf_file(asf_path));
}

LoadedMotion load_motion(const std::filesystem::path& asf_path,
                         const std::filesystem::path& amc_path, double fps) {
  check_fps(fps);
  const LoadedSkeleton skeleton = load_skeleton(asf_path);
  motion::AmcMotion amc = motion::read_amc_file(amc_path, skeleton.asf);
  motion::Clip clip = make_clip(skeleton.asf, amc, file_origin(asf_path, amc_path, fps));
  return LoadedMotion{std::move(clip), std::move(amc)};
}

motion::Clip load_clip(const std::filesystem::path& asf_path, const std::filesystem::path& amc_path,
                       double fps) {
  return std::move(load_motion(asf_path, amc_path, fps).clip);
}

motion::Clip demo_clip(double fps) {
  check_fps(fps);
  motion::ClipRecipe recipe;
  recipe.source.name = "demo";
  recipe.source.demo_strides = kDemoStrides;
  recipe.source.fps = fps;
  try {
    return motion::ClipBuilder(recipe).build();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("<demo>: unusable motion: ") + e.what());
  }
}

}  // namespace mocap::cli
