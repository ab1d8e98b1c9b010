#include "clip_loading.hpp"

#include <cmath>
#include <stdexcept>

#include "command.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/bvh.hpp"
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

// A BVH file is skeleton and motion at its own frame rate (Frame Time).
LoadedMotion load_bvh_motion(const std::filesystem::path& bvh_path) {
  motion::BvhMotion bvh = motion::read_bvh_file(bvh_path);
  motion::Clip clip =
      make_clip(bvh.skeleton, bvh.motion, file_origin(bvh_path, bvh_path, bvh.fps()));
  return LoadedMotion{std::move(clip), std::move(bvh.motion)};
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
  if (motion::is_bvh_path(asf_path))
    return make_loaded_skeleton(asf_path.string(), motion::read_bvh_file(asf_path).skeleton);
  return make_loaded_skeleton(asf_path.string(), motion::read_asf_file(asf_path));
}

LoadedMotion load_motion(const std::filesystem::path& asf_path,
                         const std::filesystem::path& amc_path, double fps) {
  if (motion::is_bvh_path(asf_path)) {
    if (!amc_path.empty())
      throw UsageError("a BVH file carries its motion: give no motion file after " +
                       asf_path.string());
    return load_bvh_motion(asf_path);
  }
  if (amc_path.empty()) throw UsageError("missing the AMC motion file for " + asf_path.string());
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
