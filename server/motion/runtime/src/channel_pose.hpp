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

// A rotation being composed factor by factor, with its time derivative.
struct RotationWithRate {
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
  glm::dquat rate{0.0, 0.0, 0.0, 0.0};

  // rotation <- factor * rotation, where factor = axis_rotation(axis, angle) and the angle
  // changes by angle_rate radians per second: d(F q) = F' q + F q', F' = (angle_rate / 2) *
  // (-sin, cos * e_axis) of the half angle (read back from the factor itself).
  void apply(const glm::dquat& factor, int axis, double angle_rate) noexcept {
    glm::dquat factor_rate(-factor[axis], 0.0, 0.0, 0.0);  // (w, x, y, z)
    factor_rate[axis] = factor.w;
    factor_rate = factor_rate * (0.5 * angle_rate);
    rate = factor_rate * rotation + factor * rate;
    rotation = factor * rotation;
  }
};

// Writes output[b] for every bone, parents first. value_of(channel) returns the channel's
// value (angles in `unit`). With skip_root the root's pose is left to the caller, but its
// added_length is still cleared so children place themselves correctly. When `rates` is not
// empty, rate_of(channel) returns the channel's time derivative (`unit` per second) and rates[b]
// gets the derivative of output[b]; the values are the same either way, bit for bit.
template <typename ValueOf, typename RateOf>
void local_poses_from_channels(const Skeleton& skeleton, AngleUnit unit, ValueOf&& value_of,
                               RateOf&& rate_of, std::span<LocalPose> output,
                               std::span<LocalPoseRate> rates, bool skip_root) noexcept {
  const bool with_rates = !rates.empty();
  const std::span<const BoneConstants> bones = skeleton.bones();
  const std::span<const Dof> dofs = skeleton.channel_dofs();
  for (const int bone_index : skeleton.evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    LocalPose& local = output[index];
    if (bone.parent < 0 && skip_root) {
      local.added_length = 0.0;
      if (with_rates) rates[index].added_length = 0.0;
      continue;
    }
    glm::dvec3 root_angles(0.0), root_angle_rates(0.0);
    glm::dvec3 translation(0.0), translation_rate(0.0);
    RotationWithRate rotation;
    double added_length = 0.0, added_length_rate = 0.0;
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t channel = bone.channel_offset + k;
      const double value = value_of(channel);
      const double rate = with_rates ? rate_of(channel) : 0.0;
      switch (dofs[channel]) {
        case Dof::rx:
        case Dof::ry:
        case Dof::rz: {
          const int axis = static_cast<int>(dofs[channel]) - static_cast<int>(Dof::rx);
          if (bone.parent < 0) {
            root_angles[axis] += to_radians(value, unit);
            root_angle_rates[axis] += to_radians(rate, unit);
          } else {  // first listed dof is applied first, i.e. is the rightmost factor
            const glm::dquat factor = axis_rotation(axis, to_radians(value, unit));
            if (with_rates)
              rotation.apply(factor, axis, to_radians(rate, unit));
            else
              rotation.rotation = factor * rotation.rotation;
          }
          break;
        }
        case Dof::tx:
        case Dof::ty:
        case Dof::tz: {
          const int axis = static_cast<int>(dofs[channel]) - static_cast<int>(Dof::tx);
          translation[axis] += value;
          translation_rate[axis] += rate;
          break;
        }
        case Dof::l:
          added_length += value;
          added_length_rate += rate;
          break;
      }
    }
    local.added_length = added_length;
    if (bone.parent < 0) {
      const RootConstants& root = skeleton.root();
      if (with_rates) {
        // euler_rotation's factors, in the same order and arithmetic.
        for (const char letter : root.axis_order) {
          const int axis = axis_index(letter);
          rotation.apply(axis_rotation(axis, root_angles[axis]), axis, root_angle_rates[axis]);
        }
        local.rotation = root.orientation * rotation.rotation;
        rates[index] = {root.orientation * rotation.rate, translation_rate, added_length_rate};
      } else {
        local.rotation = root.orientation * euler_rotation(root_angles, root.axis_order);
      }
      local.translation = root.position + translation;
    } else {
      const auto parent = static_cast<std::size_t>(bone.parent);
      const BoneConstants& parent_bone = bones[parent];
      local.rotation = bone.axis * rotation.rotation * bone.axis_inverse;
      local.translation =
          parent_bone.direction * (parent_bone.length + output[parent].added_length) +
          bone.axis * translation;
      if (with_rates)
        rates[index] = {
            bone.axis * rotation.rate * bone.axis_inverse,
            parent_bone.direction * rates[parent].added_length + bone.axis * translation_rate,
            added_length_rate};
    }
  }
}

// Values only.
template <typename ValueOf>
void local_poses_from_channels(const Skeleton& skeleton, AngleUnit unit, ValueOf&& value_of,
                               std::span<LocalPose> output, bool skip_root) noexcept {
  local_poses_from_channels(
      skeleton, unit, value_of, [](std::size_t) { return 0.0; }, output, {}, skip_root);
}

}  // namespace mocap::motion::detail
