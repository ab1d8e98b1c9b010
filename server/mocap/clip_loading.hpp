#pragma once
// Loading a skeleton and motion from files (or the embedded demo) into a motion::Clip, raw form
// only (the modes that need the fit or the loop add it: clip_building.hpp). Every failure
// becomes a UsageError or ParseError that names the file.

#include <filesystem>
#include <memory>
#include <string>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::cli {

// A skeleton on its own: a retarget target, or a source to scale.
struct LoadedSkeleton {
  std::string source;  // file path, or "<demo>"
  motion::AsfSkeleton asf;
  std::unique_ptr<motion::Skeleton> skeleton;
};

// A clip and the frames as read, for a command that passes them on as written (retarget).
struct LoadedMotion {
  motion::Clip clip;
  motion::AmcMotion amc;
};

// An ASF file, or the skeleton of a BVH file (is_bvh_path).
LoadedSkeleton load_skeleton(const std::filesystem::path& asf_path);
// ASF + AMC at `fps`; or a BVH file as `asf_path` with an empty `amc_path`, at the BVH's own
// frame rate (`fps` unused). UsageError when the motion file is missing or is given after a BVH.
LoadedMotion load_motion(const std::filesystem::path& asf_path,
                         const std::filesystem::path& amc_path, double fps);
// load_motion's clip; its origin names the files and the fps.
motion::Clip load_clip(const std::filesystem::path& asf_path, const std::filesystem::path& amc_path,
                       double fps);

// The embedded demo: a synthetic run of a few seconds on the synthetic skeleton.
motion::Clip demo_clip(double fps);

// The raw form of `amc` on `asf`, recorded as coming from `origin`; UsageError naming
// origin.skeleton_file or origin.motion_file for a skeleton or motion that cannot be played.
motion::Clip make_clip(const motion::AsfSkeleton& asf, const motion::AmcMotion& amc,
                       motion::ClipOrigin origin);

// Throws UsageError unless fps is finite and in (0, 100000].
void check_fps(double fps);

}  // namespace mocap::cli
