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
  using detail::Lanes4;
  static_assert(offsetof(LocalPose, added_length) == offsetof(LocalPose, translation) + 24);
  static_assert(offsetof(WorldPose, tip) == offsetof(WorldPose, origin) + 24);
  const std::span<const BoneConstants> bones = skeleton->bones();
  for (const int bone_index : skeleton->evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    const LocalPose& local = input[index];
    WorldPose& world = output[index];
    Lanes4 rotation = detail::quat_lanes(local.rotation);
    Lanes4 origin = detail::load4(&local.translation.x);  // lane 3: added_length, unused
    if (bone.parent >= 0) {
      const WorldPose& parent = output[static_cast<std::size_t>(bone.parent)];
      const Lanes4 parent_rotation = detail::quat_lanes(parent.rotation);
      origin = detail::load4(&parent.origin.x) + detail::rotate(parent_rotation, origin);
      rotation = detail::quat_multiply(parent_rotation, rotation);
    }
    detail::store_quat(world.rotation, rotation);
    // One 4-lane store, which the children's 4-lane loads forward from (three element stores
    // cost a store-forwarding stall on every parent-child step); lane 3 keeps tip.x as it was.
    origin[3] = world.tip.x;
    detail::store4(&world.origin.x, origin);
    if (tips) {
      const Lanes4 offset = detail::load3(&bone.direction.x) * (bone.length + local.added_length);
      detail::store3(&world.tip.x, origin + detail::rotate(rotation, offset));
    }
  }
  return true;
}

}  // namespace mocap::motion
