// The ROS names of bones and joints (joint_names.hpp) that `mocap urdf` and JointState publishers
// share: sanitising, uniqueness, and which dofs get a joint.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/joint_names.hpp"

namespace mocap::motion {
namespace {

AsfBone bone(std::string name, std::vector<Dof> dofs, int parent) {
  AsfBone b;
  b.name = std::move(name);
  b.dofs = std::move(dofs);
  b.parent = parent;
  return b;
}

TEST(RosName, KeepsRosNamesAndReplacesEveryOtherByte) {
  EXPECT_EQ(ros_name("lfemur"), "lfemur");
  EXPECT_EQ(ros_name("Left_Arm2"), "Left_Arm2");
  EXPECT_EQ(ros_name("Left Arm:Hand"), "Left_Arm_Hand");
  EXPECT_EQ(ros_name("a-b.c/d\"<&>"), "a_b_c_d____");
  EXPECT_EQ(ros_name("2ndToe"), "_2ndToe");
  EXPECT_EQ(ros_name(""), "_");
  EXPECT_EQ(ros_name("h\xC3\xA4nd"), "h__nd");  // one '_' per byte of the UTF-8 character
}

TEST(RosBoneNames, LaterBonesWithATakenNameGetTheFirstFreeSuffix) {
  AsfSkeleton skeleton;
  skeleton.bones = {bone("root", {}, -1), bone("a b", {}, 0), bone("a_b", {}, 1),
                    bone("a:b", {}, 2), bone("a_b_2", {}, 0)};
  EXPECT_EQ(ros_bone_names(skeleton),
            (std::vector<std::string>{"root", "a_b", "a_b_2", "a_b_3", "a_b_2_2"}));
}

TEST(RosJoints, OneJointPerNonRootRotationOrTranslationDofInChannelOrder) {
  AsfSkeleton skeleton;
  skeleton.bones = {
      bone("root", {Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz}, -1),
      bone("lfemur", {Dof::rx, Dof::ry, Dof::rz}, 0),
      bone("odd bone", {Dof::rz, Dof::l, Dof::tx, Dof::rz}, 1),
  };
  const std::vector<RosJoint> joints = ros_joints(skeleton);
  ASSERT_EQ(joints.size(), 6u);
  const std::vector<std::string> names{"lfemur_rx",   "lfemur_ry",   "lfemur_rz",
                                       "odd_bone_rz", "odd_bone_tx", "odd_bone_rz_2"};
  const std::vector<std::size_t> dof_indices{0, 1, 2, 0, 2, 3};
  for (std::size_t j = 0; j < joints.size(); ++j) {
    EXPECT_EQ(joints[j].name, names[j]);
    EXPECT_EQ(joints[j].dof_index, dof_indices[j]) << names[j];
    EXPECT_EQ(joints[j].bone, j < 3 ? 1 : 2) << names[j];
    EXPECT_EQ(joints[j].dof,
              skeleton.bones[static_cast<std::size_t>(joints[j].bone)].dofs[joints[j].dof_index]);
  }
}

}  // namespace
}  // namespace mocap::motion
