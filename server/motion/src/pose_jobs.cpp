#include <cmath>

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
  const std::span<const BoneConstants> bones = skeleton->bones();
  const std::span<const Dof> dofs = skeleton->channel_dofs();
  // Parents first: a child's origin moves with its parent's `l` dofs.
  for (const int bone_index : skeleton->evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    glm::dvec3 root_angles(0.0);
    glm::dvec3 translation(0.0);
    glm::dquat rotation(1.0, 0.0, 0.0, 0.0);
    double added_length = 0.0;
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t channel = bone.channel_offset + k;
      const double value = channels[channel];
      switch (dofs[channel]) {
        case Dof::rx:
        case Dof::ry:
        case Dof::rz: {
          const int axis = static_cast<int>(dofs[channel]) - static_cast<int>(Dof::rx);
          if (bone.parent < 0)
            root_angles[axis] += to_radians(value, angle_unit);
          else  // first listed dof is applied first, i.e. is the rightmost factor
            rotation = axis_rotation(axis, to_radians(value, angle_unit)) * rotation;
          break;
        }
        case Dof::tx:
        case Dof::ty:
        case Dof::tz:
          translation[static_cast<int>(dofs[channel]) - static_cast<int>(Dof::tx)] += value;
          break;
        case Dof::l:
          added_length += value;
          break;
      }
    }
    LocalPose& local = output[index];
    local.added_length = added_length;
    if (bone.parent < 0) {
      const RootConstants& root = skeleton->root();
      local.rotation = root.orientation * euler_rotation(root_angles, root.axis_order);
      local.translation = root.position + translation;
    } else {
      const auto parent = static_cast<std::size_t>(bone.parent);
      const BoneConstants& parent_bone = bones[parent];
      local.rotation = bone.axis * rotation * bone.axis_inverse;
      local.translation =
          parent_bone.direction * (parent_bone.length + output[parent].added_length) +
          bone.axis * translation;
    }
  }
  return true;
}

bool LocalToWorldJob::Validate() const {
  if (skeleton == nullptr) return false;
  return input.size() == skeleton->bone_count() && output.size() == skeleton->bone_count();
}

bool LocalToWorldJob::Run() const {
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
    world.tip =
        world.origin + world.rotation * (bone.direction * (bone.length + local.added_length));
  }
  return true;
}

}  // namespace mocap::motion
