#pragma once
// World poses of a skeleton from AMC frames or from a raw clip, with reusable buffers.

#include <span>
#include <vector>

#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::cli {

class PoseEvaluator {
 public:
  explicit PoseEvaluator(const motion::Skeleton& skeleton);

  // World pose of one frame's channel values (Skeleton::channel_dofs layout).
  std::span<const motion::WorldPose> from_channels(std::span<const double> channels,
                                                   motion::AngleUnit unit);
  // World pose of a raw clip at `time` seconds (clamped to the clip by RawSampleJob).
  std::span<const motion::WorldPose> from_clip(const motion::RawClip& clip, double time);

 private:
  std::span<const motion::WorldPose> to_world();

  const motion::Skeleton* skeleton_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::WorldPose> world_;
};

}  // namespace mocap::cli
