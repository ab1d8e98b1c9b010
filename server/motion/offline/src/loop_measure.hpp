#pragma once
// World-space change measures shared by the loop search (calm seams) and the loop report.
//
// With p_j the joints (root origin, then every bone tip) at frames f - 2 .. f + 2, dt apart:
// position |p1 - p0|, velocity |(p1 - p0) - (p0 - p-1)| / dt, acceleration
// |(p2 - 2 p1 + p0) - (p0 - 2 p-1 + p-2)| / dt^2, each the max over joints.

#include <algorithm>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::detail {

struct Changes {
  double position = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
};

// p[0..4] are the joint sets at f - 2 .. f + 2.
inline Changes joint_changes(const std::vector<glm::dvec3>* p, double dt) {
  Changes out;
  for (std::size_t j = 0; j < p[2].size(); ++j) {
    const glm::dvec3 step_after = p[3][j] - p[2][j];
    const glm::dvec3 step_before = p[2][j] - p[1][j];
    const glm::dvec3 curve_after = p[4][j] - 2.0 * p[3][j] + p[2][j];
    const glm::dvec3 curve_before = p[2][j] - 2.0 * p[1][j] + p[0][j];
    out.position = std::max(out.position, glm::length(step_after));
    out.velocity = std::max(out.velocity, glm::length(step_after - step_before) / dt);
    out.acceleration =
        std::max(out.acceleration, glm::length(curve_after - curve_before) / (dt * dt));
  }
  return out;
}

inline void world_joints(const Skeleton& skeleton, std::span<const LocalPose> local,
                         std::vector<WorldPose>& world, std::vector<glm::dvec3>& joints) {
  LocalToWorldJob{&skeleton, local, world}.Run();
  joints.resize(world.size() + 1);
  joints[0] = world[0].origin;
  for (std::size_t b = 0; b < world.size(); ++b) joints[b + 1] = world[b].tip;
}

}  // namespace mocap::motion::detail
