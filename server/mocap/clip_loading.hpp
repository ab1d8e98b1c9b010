#pragma once
// Loading a skeleton and motion from files (or the embedded demo) into evaluation-ready form.
// Every failure becomes a UsageError or ParseError that names the file.

#include <filesystem>
#include <memory>
#include <string>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::cli {

struct LoadedSkeleton {
  std::string source;  // file path, or "<demo>"
  motion::AsfSkeleton asf;
  std::unique_ptr<motion::Skeleton> skeleton;
};

struct LoadedClip {
  LoadedSkeleton skeleton;
  std::string motion_source;
  motion::AmcMotion amc;
  std::unique_ptr<motion::RawClip> raw;  // sampled at the fps given to the loader
};

LoadedSkeleton load_skeleton(const std::filesystem::path& asf_path);
LoadedClip load_clip(const std::filesystem::path& asf_path, const std::filesystem::path& amc_path,
                     double fps);

// The embedded demo: a synthetic run of a few seconds on the synthetic skeleton.
LoadedClip demo_clip(double fps);

// Throws UsageError unless fps is finite and in (0, 100000].
void check_fps(double fps);

}  // namespace mocap::cli
