#include "asf_from_wire.hpp"

#include <array>

#include <glm/vec3.hpp>

namespace mocap::ctl {

namespace {

glm::dvec3 to_vec(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }

// protocol::Dof and motion::Dof share the SPEC.md numbering (rx = 0 ... l = 6).
motion::Dof from_wire(protocol::Dof dof) { return static_cast<motion::Dof>(dof); }

}  // namespace

motion::AsfSkeleton asf_from_wire(const protocol::Skeleton& skeleton) {
  motion::AsfSkeleton asf;
  asf.name = skeleton.name;
  asf.units.length = skeleton.length_unit;
  asf.units.angle = skeleton.angle_unit == protocol::AngleUnit::degrees
                        ? motion::AngleUnit::degrees
                        : motion::AngleUnit::radians;
  asf.root.position = to_vec(skeleton.root_position);
  asf.root.orientation = to_vec(skeleton.root_orientation);
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    const protocol::Bone& wire = skeleton.bones[b];
    motion::AsfBone bone;
    bone.id = static_cast<int>(b);
    bone.name = wire.name;
    bone.parent = wire.parent;
    bone.direction = to_vec(wire.direction);
    bone.length = wire.length;
    bone.axis = to_vec(wire.axis);
    bone.axis_order = wire.axis_order;
    for (const protocol::Dof dof : wire.dofs) bone.dofs.push_back(from_wire(dof));
    for (const protocol::DofLimit& limit : wire.limits)
      bone.limits.push_back({limit.min, limit.max});
    asf.bones.push_back(std::move(bone));
  }
  return asf;
}

}  // namespace mocap::ctl
