#include <cmath>

#include "channel_pose.hpp"
#include "cpu_clones.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {

bool DofsToLocalJob::Validate() const {
  if (skeleton == nullptr) return false;
  if (angle_unit != AngleUnit::degrees && angle_unit != AngleUnit::radians) return false;
  if (channels.size() != skeleton->channel_count()) return false;
  if (output.size() != skeleton->bone_count()) return false;
  for (const double value : channels)
    if (!std::isfinite(value)) return false;
  return true;
}

bool DofsToLocalJob::Run() const {
  if (!Validate()) return false;
  detail::local_poses_from_channels(
      *skeleton, angle_unit, [this](std::size_t channel) { return channels[channel]; }, output,
      /*skip_root=*/false);
  return true;
}

bool LocalToWorldJob::Validate() const {
  if (skeleton == nullptr) return false;
  return input.size() == skeleton->bone_count() && output.size() == skeleton->bone_count();
}

MOCAP_CPU_CLONES bool LocalToWorldJob::Run() const {
  if (!Validate()) return false;
  const std::span<const BoneConstants> bones = skeleton->bones();
  for (const int bone_index : skeleton->evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    const LocalPose& local = input[index];
    WorldPose& world = output[index];
    if (bone.parent < 0) {
      world.rotation = local.rotation;
      world.origin = local.translation;
    } else {
      const WorldPose& parent = output[static_cast<std::size_t>(bone.parent)];
      world.rotation = parent.rotation * local.rotation;
      world.origin = parent.origin + parent.rotation * local.translation;
    }
    if (tips)
      world.tip =
          world.origin + world.rotation * (bone.direction * (bone.length + local.added_length));
  }
  return true;
}

}  // namespace mocap::motion
