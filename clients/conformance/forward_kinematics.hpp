#pragma once
// Acclaim ASF/AMC forward kinematics from a SKELETON message, written independently of the
// server's motion library so QUERY answers can be checked against the SPEC's definitions
// (SPEC 4.2, 5.7: the clip's ASF values, AMC-order dof values, `axis_order` application order).

#include <span>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "mocap/protocol/messages.hpp"

namespace mocap::conformance {

struct WorldBone {
  glm::dquat rotation{1, 0, 0, 0};
  glm::dvec3 origin{0};
  glm::dvec3 tip{0};
  glm::dquat local_rotation{1, 0, 0, 0};  // relative to the parent frame
};

// `dof_values` holds every bone's values in ASF order (each bone's dofs in its `dofs` order, in
// the skeleton's angle unit), i.e. a dof_values pose of all bones. Throws CaseFailure when the
// skeleton has a cycle or the value count does not match.
std::vector<WorldBone> forward_kinematics(const protocol::Skeleton& skeleton,
                                          std::span<const double> dof_values);

// Rotation distance ignoring the sign of a unit quaternion (q and -q are the same rotation).
double rotation_distance(const glm::dquat& a, const glm::dquat& b);

}  // namespace mocap::conformance
