#pragma once
// Channel values -> local bone poses without a channel buffer, shared by the fitted and the
// looped clip samplers and DofsToLocalJob (docs/conventions.md): a sampler
// supplies each channel's value through a callback so nothing has to be stored first.

#include <cstddef>
#include <span>

#include "mocap/motion/angles.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::detail {

// Writes output[b] for every bone, parents first. value_of(channel) returns the channel's
// value (angles in `unit`). With skip_root the root's pose is left to the caller, but its
// added_length is still cleared so children place themselves correctly.
template <typename ValueOf>
void local_poses_from_channels(const Skeleton& skeleton, AngleUnit unit, ValueOf&& value_of,
                               std::span<LocalPose> output, bool skip_root) noexcept {
  const std::span<const BoneConstants> bones = skeleton.bones();
  const std::span<const Dof> dofs = skeleton.channel_dofs();
  for (const int bone_index : skeleton.evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    LocalPose& local = output[index];
    if (bone.parent < 0 && skip_root) {
      local.added_length = 0.0;
      continue;
    }
    glm::dvec3 root_angles(0.0);
    glm::dvec3 translation(0.0);
    glm::dquat rotation(1.0, 0.0, 0.0, 0.0);
    double added_length = 0.0;
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t channel = bone.channel_offset + k;
      const double value = value_of(channel);
      switch (dofs[channel]) {
        case Dof::rx:
        case Dof::ry:
        case Dof::rz: {
          const int axis = static_cast<int>(dofs[channel]) - static_cast<int>(Dof::rx);
          if (bone.parent < 0)
            root_angles[axis] += to_radians(value, unit);
          else  // first listed dof is applied first, i.e. is the rightmost factor
            rotation = axis_rotation(axis, to_radians(value, unit)) * rotation;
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
    local.added_length = added_length;
    if (bone.parent < 0) {
      const RootConstants& root = skeleton.root();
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
}

}  // namespace mocap::motion::detail
