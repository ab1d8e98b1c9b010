#include "pose_evaluator.hpp"

#include <stdexcept>

namespace mocap::cli {

PoseEvaluator::PoseEvaluator(const motion::Skeleton& skeleton)
    : skeleton_(&skeleton), local_(skeleton.bone_count()), world_(skeleton.bone_count()) {}

std::span<const motion::WorldPose> PoseEvaluator::from_channels(std::span<const double> channels,
                                                                motion::AngleUnit unit) {
  const motion::DofsToLocalJob job{
      .skeleton = skeleton_, .channels = channels, .angle_unit = unit, .output = local_};
  if (!job.Run()) throw std::runtime_error("DofsToLocalJob rejected its inputs");
  const motion::LocalToWorldJob fk{.skeleton = skeleton_, .input = local_, .output = world_};
  if (!fk.Run()) throw std::runtime_error("LocalToWorldJob rejected its inputs");
  return world_;
}

}  // namespace mocap::cli
