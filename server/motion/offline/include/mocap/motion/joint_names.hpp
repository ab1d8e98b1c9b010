#pragma once
// ROS names of a skeleton's bones and joints: the URDF links and joints `mocap urdf` writes, the
// TF frames, and the JointState names a publisher sends. One definition, so that the URDF and
// every publisher agree on them (docs/urdf.md).

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

// `name` as a ROS name, [A-Za-z_][A-Za-z0-9_]*: every byte outside [A-Za-z0-9_] becomes '_' (a
// space, a ':' of a BVH link bone, each byte of a non-ASCII UTF-8 character), a leading digit
// gets a '_' in front, and an empty name becomes "_". E.g. "Left Arm:Hand" -> "Left_Arm_Hand".
std::string ros_name(std::string_view name);

// One ROS name per bone, indexed as skeleton.bones, all different: ros_name of the bone's name;
// a bone whose ros_name an earlier bone (bone order) already has gets the first of "_2", "_3",
// ... appended that makes it unique.
std::vector<std::string> ros_bone_names(const AsfSkeleton& skeleton);

// A dof that one URDF joint moves, and that joint's (and JointState's) name.
struct RosJoint {
  int bone = 0;               // index into skeleton.bones
  std::size_t dof_index = 0;  // index into the bone's dofs (the AMC value order)
  Dof dof = Dof::rx;
  std::string name;  // "<bone>_<dof>", e.g. "lfemur_rx"; a dof the same bone lists
                     // again gets "_2", "_3", ...: "lfemur_rx_2"
};

// The joints of every non-root bone's rx ry rz tx ty tz dofs, in channel order (bone order, then
// dof order). The root's dofs have none (the root's pose is TF's), nor have `l` dofs (a URDF
// joint cannot change a link's length).
std::vector<RosJoint> ros_joints(const AsfSkeleton& skeleton);

}  // namespace mocap::motion
