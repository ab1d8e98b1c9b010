// Building the runtime Skeleton: constants, channel layout, evaluation order and errors.

#include <stdexcept>

#include <gtest/gtest.h>

#include "fk_test_helpers.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::test {
namespace {

const glm::dvec3 kX(1, 0, 0), kY(0, 1, 0);

AsfSkeleton two_bone_skeleton() {
  AsfSkeleton asf = make_skeleton();
  const int upper = add_bone(asf, "upper", 0, kX, 2.0, {0, 0, 90}, {Dof::rx, Dof::rz});
  add_bone(asf, "lower", upper, kY, 3.0, {}, {Dof::ry});
  return asf;
}

TEST(Skeleton, PrecomputesBoneConstants) {
  const Skeleton skeleton(two_bone_skeleton());
  ASSERT_EQ(skeleton.bone_count(), 3u);
  EXPECT_EQ(skeleton.bone_name(1), "upper");
  EXPECT_EQ(skeleton.find_bone("lower"), 2);
  EXPECT_EQ(skeleton.find_bone("missing"), -1);
  const BoneConstants& upper = skeleton.bone(1);
  expect_near(upper.offset, {2, 0, 0}, 0.0, "upper d");
  expect_near(upper.parent_offset, {0, 0, 0}, 0.0, "upper parent d");
  expect_near(upper.axis * kX, kY, 1e-15, "upper L x");
  expect_near(upper.axis_inverse * kY, kX, 1e-15, "upper L^-1 y");
  const BoneConstants& lower = skeleton.bone(2);
  expect_near(lower.offset, {0, 3, 0}, 0.0, "lower d");
  expect_near(lower.parent_offset, {2, 0, 0}, 0.0, "lower parent d");
  EXPECT_EQ(lower.parent, 1);
}

TEST(Skeleton, ChannelLayoutMatchesAmcMotionOffsets) {
  const AsfSkeleton asf = two_bone_skeleton();
  const Skeleton skeleton(asf);
  const AmcMotion motion = make_motion(asf, {});
  EXPECT_EQ(skeleton.channel_count(), 9u);
  EXPECT_EQ(skeleton.channel_count(), motion.channels_per_frame);
  EXPECT_EQ(std::vector<std::size_t>(skeleton.channel_offsets().begin(),
                                     skeleton.channel_offsets().end()),
            motion.channel_offset);
  EXPECT_EQ(std::vector<std::size_t>(skeleton.channel_offsets().begin(),
                                     skeleton.channel_offsets().end()),
            (std::vector<std::size_t>{0, 6, 8}));
  ASSERT_EQ(skeleton.bone_dofs(1).size(), 2u);
  EXPECT_EQ(skeleton.bone_dofs(1)[1], Dof::rz);
  EXPECT_EQ(skeleton.channel_dofs()[8], Dof::ry);
}

template <typename Mutate>
std::string construction_error(Mutate mutate) {
  AsfSkeleton asf = two_bone_skeleton();
  mutate(asf);
  try {
    Skeleton skeleton(asf);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "no error";
}

TEST(Skeleton, RejectsEmptySkeleton) {
  EXPECT_NE(construction_error([](AsfSkeleton& s) { s.bones.clear(); }).find("no bones"),
            std::string::npos);
}

TEST(Skeleton, RejectsRootWithParent) {
  EXPECT_NE(construction_error([](AsfSkeleton& s) { s.bones[0].parent = 1; }).find("root"),
            std::string::npos);
}

TEST(Skeleton, RejectsBoneMissingFromHierarchy) {
  const std::string message = construction_error([](AsfSkeleton& s) { s.bones[2].parent = -1; });
  EXPECT_NE(message.find("'lower'"), std::string::npos) << message;
  EXPECT_NE(message.find("hierarchy"), std::string::npos) << message;
}

TEST(Skeleton, RejectsParentOutOfRange) {
  const std::string message = construction_error([](AsfSkeleton& s) { s.bones[2].parent = 7; });
  EXPECT_NE(message.find("invalid parent index 7"), std::string::npos) << message;
}

TEST(Skeleton, RejectsParentCycle) {
  const std::string message = construction_error([](AsfSkeleton& s) { s.bones[1].parent = 2; });
  EXPECT_NE(message.find("not reachable from the root"), std::string::npos) << message;
}

TEST(Skeleton, RejectsBadAxisOrder) {
  const std::string message = construction_error([](AsfSkeleton& s) {
    s.bones[1].axis_order = {'X', 'X', 'Z'};
  });
  EXPECT_NE(message.find("'upper'"), std::string::npos) << message;
  EXPECT_NE(message.find("XXZ"), std::string::npos) << message;
}

TEST(Skeleton, RejectsNegativeLength) {
  const std::string message = construction_error([](AsfSkeleton& s) { s.bones[2].length = -1; });
  EXPECT_NE(message.find("length"), std::string::npos) << message;
}

TEST(Skeleton, RejectsNonFiniteDirection) {
  const std::string message =
      construction_error([](AsfSkeleton& s) { s.bones[1].direction.y = std::nan(""); });
  EXPECT_NE(message.find("direction"), std::string::npos) << message;
}

TEST(Skeleton, RejectsDuplicateBoneNames) {
  const std::string message = construction_error([](AsfSkeleton& s) { s.bones[2].name = "upper"; });
  EXPECT_NE(message.find("'upper' is used by indices 1 and 2"), std::string::npos) << message;
}

TEST(ScaleBoneLengths, ScalesOnlyNamedBones) {
  const AsfSkeleton asf = two_bone_skeleton();
  const std::vector<BoneLengthScale> scales{{"lower", 0.1}};
  const AsfSkeleton scaled = scale_bone_lengths(asf, scales);
  EXPECT_DOUBLE_EQ(scaled.bones[2].length, 0.3);
  EXPECT_EQ(scaled.bones[1].length, 2.0);
  EXPECT_EQ(scaled.bones[2].direction, asf.bones[2].direction);
}

TEST(ScaleBoneLengths, RejectsUnknownBoneRootAndBadFactor) {
  const AsfSkeleton asf = two_bone_skeleton();
  const std::vector<BoneLengthScale> unknown{{"tail", 0.5}};
  const std::vector<BoneLengthScale> root{{"root", 0.5}};
  const std::vector<BoneLengthScale> negative{{"lower", -0.5}};
  EXPECT_THROW(scale_bone_lengths(asf, unknown), std::invalid_argument);
  EXPECT_THROW(scale_bone_lengths(asf, root), std::invalid_argument);
  EXPECT_THROW(scale_bone_lengths(asf, negative), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::motion::test
