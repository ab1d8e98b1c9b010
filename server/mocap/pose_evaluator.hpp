#pragma once
// World poses of a skeleton from one frame's channel values (`mocap fk`), with reusable buffers.
// A clip at any time is motion::ClipSampler's.

#include <span>
#include <vector>

#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::cli {

class PoseEvaluator {
 public:
  explicit PoseEvaluator(const motion::Skeleton& skeleton);

  // World pose of one frame's channel values (Skeleton::channel_dofs layout).
  std::span<const motion::WorldPose> from_channels(std::span<const double> channels,
                                                   motion::AngleUnit unit);

 private:
  const motion::Skeleton* skeleton_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::WorldPose> world_;
};

}  // namespace mocap::cli
