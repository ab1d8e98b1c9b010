#pragma once
// World-space joint comparison for the multilevel fitter and loop: the same measure as
// fit_clip (root origin and every bone tip) and the same lever-arm blame weights.

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

#include <glm/geometric.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::detail {

// World length per channel unit: for angles the longest bone chain below the channel's bone
// (how far a tip moves per radian) times radians per unit; translations 1.
inline std::vector<double> channel_lever_arms(const Skeleton& skeleton, AngleUnit unit) {
  std::vector<double> reach(skeleton.bone_count(), 0.0);
  const std::span<const int> order = skeleton.evaluation_order();
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const auto index = static_cast<std::size_t>(*it);
    const BoneConstants& bone = skeleton.bone(index);
    reach[index] += bone.length;
    if (bone.parent >= 0) {
      double& parent_reach = reach[static_cast<std::size_t>(bone.parent)];
      parent_reach = std::max(parent_reach, reach[index]);
    }
  }
  std::vector<double> weights(skeleton.channel_count(), 1.0);
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    const BoneConstants& bone = skeleton.bone(b);
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t channel = bone.channel_offset + k;
      if (is_angle(skeleton.channel_dofs()[channel]))
        weights[channel] = std::max(reach[b], 1e-9) * to_radians(1.0, unit);
    }
  }
  return weights;
}

// joints[0] = root origin, joints[1 + b] = tip of bone b.
inline void world_joints(std::span<const WorldPose> world, std::span<glm::dvec3> joints) noexcept {
  joints[0] = world[0].origin;
  for (std::size_t b = 0; b < world.size(); ++b) joints[b + 1] = world[b].tip;
}

inline double max_joint_distance(std::span<const glm::dvec3> a,
                                 std::span<const glm::dvec3> b) noexcept {
  double worst = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) worst = std::max(worst, glm::distance(a[j], b[j]));
  return worst;
}

// Frame-major joints of every raw frame (bone_count + 1 per frame).
inline std::vector<glm::dvec3> raw_clip_joints(const Skeleton& skeleton, const RawClip& clip) {
  const std::size_t joint_count = skeleton.bone_count() + 1;
  std::vector<glm::dvec3> joints(clip.frame_count() * joint_count);
  std::vector<WorldPose> world(skeleton.bone_count());
  for (std::size_t f = 0; f < clip.frame_count(); ++f) {
    LocalToWorldJob{&skeleton, clip.frame_pose(f), world}.Run();
    world_joints(world, std::span<glm::dvec3>(joints).subspan(f * joint_count, joint_count));
  }
  return joints;
}

}  // namespace mocap::motion::detail
