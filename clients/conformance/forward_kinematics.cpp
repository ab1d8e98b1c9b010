#include "forward_kinematics.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

glm::dquat axis_rotation(char axis, double angle) {
  const glm::dvec3 unit(axis == 'X' ? 1.0 : 0.0, axis == 'Y' ? 1.0 : 0.0, axis == 'Z' ? 1.0 : 0.0);
  return glm::angleAxis(angle, unit);
}

// `order` lists axes in application order: "XYZ" is Rz * Ry * Rx (SPEC 5.7).
glm::dquat compose(const std::array<char, 3>& order, const std::array<double, 3>& angles) {
  glm::dquat q(1, 0, 0, 0);
  for (const char axis : order)
    q = axis_rotation(axis, angles[static_cast<std::size_t>(axis - 'X')]) * q;
  return q;
}

struct Solver {
  const protocol::Skeleton& skeleton;
  double angle_scale;
  std::vector<std::size_t> offsets;  // first dof value of each bone
  std::span<const double> values;
  std::vector<WorldBone> out;
  std::vector<double> added_length;
  std::vector<int> state;  // 0 todo, 1 in progress, 2 done

  std::array<double, 3> scaled(const std::array<double, 3>& angles) const {
    return {angles[0] * angle_scale, angles[1] * angle_scale, angles[2] * angle_scale};
  }

  glm::dvec3 bone_vector(std::size_t b) const {
    if (b == 0) return glm::dvec3(0);  // the root has no length
    const auto& bone = skeleton.bones[b];
    const glm::dvec3 direction(bone.direction[0], bone.direction[1], bone.direction[2]);
    return direction * (bone.length + added_length[b]);
  }

  void solve(std::size_t b) {
    if (state[b] == 2) return;
    require(state[b] == 0, "SKELETON bone parents form a cycle through bone " + std::to_string(b));
    state[b] = 1;
    const protocol::Bone& bone = skeleton.bones[b];
    glm::dquat dof_rotation(1, 0, 0, 0);
    glm::dvec3 translation(0);
    std::array<double, 3> root_angles{};
    for (std::size_t i = 0; i < bone.dofs.size(); ++i) {
      const double v = values[offsets[b] + i];
      const auto dof = static_cast<int>(bone.dofs[i]);
      if (dof <= 2) {
        // First listed dof is applied first (AMC order); the root uses its axis order instead.
        dof_rotation = axis_rotation(static_cast<char>('X' + dof), v * angle_scale) * dof_rotation;
        root_angles[static_cast<std::size_t>(dof)] = v;
      } else if (dof <= 5) {
        translation[dof - 3] += v;
      } else {
        added_length[b] += v;
      }
    }
    WorldBone& world = out[b];
    if (b == 0) {
      const glm::dquat orientation = compose(bone.axis_order, scaled(skeleton.root_orientation));
      world.local_rotation = orientation * compose(bone.axis_order, scaled(root_angles));
      world.rotation = world.local_rotation;
      world.origin = glm::dvec3(skeleton.root_position[0], skeleton.root_position[1],
                                skeleton.root_position[2]) +
                     translation;
    } else {
      if (bone.parent < 0)
        throw CaseSkipped("bone " + bone.name + " is unattached: the SPEC does not place it");
      const auto parent = static_cast<std::size_t>(bone.parent);
      solve(parent);
      const glm::dquat axis = compose(bone.axis_order, scaled(bone.axis));
      world.local_rotation = axis * dof_rotation * glm::inverse(axis);
      const glm::dvec3 local_translation = bone_vector(parent) + axis * translation;
      world.rotation = out[parent].rotation * world.local_rotation;
      world.origin = out[parent].origin + out[parent].rotation * local_translation;
    }
    world.tip = world.origin + world.rotation * bone_vector(b);
    state[b] = 2;
  }
};

}  // namespace

std::vector<WorldBone> forward_kinematics(const protocol::Skeleton& skeleton,
                                          std::span<const double> dof_values) {
  const std::size_t n = skeleton.bones.size();
  Solver solver{
      skeleton,
      skeleton.angle_unit == protocol::AngleUnit::degrees ? std::numbers::pi / 180.0 : 1.0,
      {},
      dof_values,
      std::vector<WorldBone>(n),
      std::vector<double>(n, 0.0),
      std::vector<int>(n, 0)};
  std::size_t offset = 0;
  for (const auto& bone : skeleton.bones) {
    solver.offsets.push_back(offset);
    offset += bone.dofs.size();
  }
  require(offset == dof_values.size(), "dof_values pose has " + std::to_string(dof_values.size()) +
                                           " values, the skeleton's dofs need " +
                                           std::to_string(offset));
  for (std::size_t b = 0; b < n; ++b) solver.solve(b);
  return std::move(solver.out);
}

double rotation_distance(const glm::dquat& a, const glm::dquat& b) {
  const glm::dvec4 va(a.x, a.y, a.z, a.w);
  const glm::dvec4 vb(b.x, b.y, b.z, b.w);
  return std::min(glm::length(va - vb), glm::length(va + vb));
}

}  // namespace mocap::conformance
