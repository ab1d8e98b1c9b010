#include <cmath>
#include <cstddef>

#include "channel_pose.hpp"
#include "cpu_clones.hpp"
#include "lanes.hpp"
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
  if (channel_rates.empty() != rates.empty()) return false;
  if (!rates.empty()) {
    if (channel_rates.size() != channels.size() || rates.size() != output.size()) return false;
    for (const double rate : channel_rates)
      if (!std::isfinite(rate)) return false;
  }
  return true;
}

bool DofsToLocalJob::Run() const {
  if (!Validate()) return false;
  detail::local_poses_from_channels(
      *skeleton, angle_unit, [this](std::size_t channel) { return channels[channel]; },
      [this](std::size_t channel) { return channel_rates[channel]; }, output, rates,
      /*skip_root=*/false);
  return true;
}

bool LocalToWorldJob::Validate() const {
  if (skeleton == nullptr) return false;
  if (input_rates.empty() != output_rates.empty()) return false;
  if (!input_rates.empty() && (input_rates.size() != skeleton->bone_count() ||
                               output_rates.size() != skeleton->bone_count()))
    return false;
  return input.size() == skeleton->bone_count() && output.size() == skeleton->bone_count();
}

namespace {

// The chain rule of one bone's world frame (docs/conventions.md "Velocities"): with w the
// parent's angular velocity and `arm` = parent rotation * local translation,
//   rotation' = parent_rotation' * local + parent_rotation * local'
//   origin'   = parent origin' + w x arm + parent_rotation * local translation'
//   tip'      = origin' + angular x (rotation * d) + rotation * direction * added_length'
// and the bone's own angular velocity is 2 * vec(rotation' * conj(rotation)).
struct FrameRate {
  detail::Lanes4 rotation, origin, angular;
};

[[gnu::always_inline]] inline FrameRate frame_rate(const WorldPoseRate* parent,
                                                   detail::Lanes4 parent_rotation,
                                                   detail::Lanes4 local_rotation,
                                                   detail::Lanes4 rotation, detail::Lanes4 arm,
                                                   const LocalPoseRate& local_rate) noexcept {
  using detail::Lanes4;
  const Lanes4 local_rotation_rate = detail::quat_lanes(local_rate.rotation);
  const Lanes4 translation_rate = detail::load3(&local_rate.translation.x);
  FrameRate rate;
  if (parent == nullptr) {
    rate.rotation = local_rotation_rate;
    rate.origin = translation_rate;
  } else {
    rate.rotation = detail::quat_multiply(detail::quat_lanes(parent->rotation), local_rotation) +
                    detail::quat_multiply(parent_rotation, local_rotation_rate);
    rate.origin = detail::load3(&parent->origin.x) +
                  detail::cross3(detail::load3(&parent->angular.x), arm) +
                  detail::rotate(parent_rotation, translation_rate);
  }
  const Lanes4 conjugate = rotation * Lanes4{-1.0, -1.0, -1.0, 1.0};
  rate.angular = detail::quat_multiply(rate.rotation, conjugate) * 2.0;
  return rate;
}

template <bool kRates>
[[gnu::always_inline]] inline void local_to_world(const Skeleton& skeleton,
                                                  std::span<const LocalPose> input,
                                                  std::span<WorldPose> output, bool tips,
                                                  std::span<const LocalPoseRate> input_rates,
                                                  std::span<WorldPoseRate> output_rates) noexcept {
  using detail::Lanes4;
  static_assert(offsetof(LocalPose, added_length) == offsetof(LocalPose, translation) + 24);
  static_assert(offsetof(WorldPose, tip) == offsetof(WorldPose, origin) + 24);
  const std::span<const BoneConstants> bones = skeleton.bones();
  for (const int bone_index : skeleton.evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    const LocalPose& local = input[index];
    WorldPose& world = output[index];
    const Lanes4 local_rotation = detail::quat_lanes(local.rotation);
    Lanes4 rotation = local_rotation;
    Lanes4 origin = detail::load4(&local.translation.x);  // lane 3: added_length, unused
    Lanes4 parent_rotation{};
    Lanes4 arm{};
    const WorldPoseRate* parent_rate = nullptr;
    if (bone.parent >= 0) {
      const auto parent_index = static_cast<std::size_t>(bone.parent);
      const WorldPose& parent = output[parent_index];
      parent_rotation = detail::quat_lanes(parent.rotation);
      arm = detail::rotate(parent_rotation, origin);
      origin = detail::load4(&parent.origin.x) + arm;
      rotation = detail::quat_multiply(parent_rotation, rotation);
      if constexpr (kRates) parent_rate = &output_rates[parent_index];
    }
    detail::store_quat(world.rotation, rotation);
    // One 4-lane store, which the children's 4-lane loads forward from (three element stores
    // cost a store-forwarding stall on every parent-child step); lane 3 keeps tip.x as it was.
    origin[3] = world.tip.x;
    detail::store4(&world.origin.x, origin);
    Lanes4 bone_vector{};
    if (tips) {
      const Lanes4 offset = detail::load3(&bone.direction.x) * (bone.length + local.added_length);
      bone_vector = detail::rotate(rotation, offset);
      detail::store3(&world.tip.x, origin + bone_vector);
    }
    if constexpr (kRates) {
      const LocalPoseRate& local_rate = input_rates[index];
      const FrameRate rate =
          frame_rate(parent_rate, parent_rotation, local_rotation, rotation, arm, local_rate);
      WorldPoseRate& world_rate = output_rates[index];
      detail::store_quat(world_rate.rotation, rate.rotation);
      detail::store3(&world_rate.origin.x, rate.origin);
      detail::store3(&world_rate.angular.x, rate.angular);
      if (tips) {
        const Lanes4 stretch =
            detail::rotate(rotation, detail::load3(&bone.direction.x) * local_rate.added_length);
        detail::store3(&world_rate.tip.x,
                       rate.origin + detail::cross3(rate.angular, bone_vector) + stretch);
      }
    }
  }
}

}  // namespace

MOCAP_CPU_CLONES bool LocalToWorldJob::Run() const {
  if (!Validate()) return false;
  if (output_rates.empty())
    local_to_world<false>(*skeleton, input, output, tips, input_rates, output_rates);
  else
    local_to_world<true>(*skeleton, input, output, tips, input_rates, output_rates);
  return true;
}

}  // namespace mocap::motion
