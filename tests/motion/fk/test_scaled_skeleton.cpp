// Scaled skeletons evaluate through the same FK: bones get their new lengths, joint angles stay.

#include <random>

#include <gtest/gtest.h>

#include "fk_test_helpers.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::test {
namespace {

TEST(ScaledSkeleton, TipsAtScaledLengthAndAnglesUnchanged) {
  AsfSkeleton asf = make_skeleton();
  const int hip = add_bone(asf, "hip", 0, glm::normalize(glm::dvec3(1, -1, 0)), 2.0);
  const int femur =
      add_bone(asf, "femur", hip, {0, -1, 0}, 7.5, {0, 0, 20}, {Dof::rx, Dof::ry, Dof::rz});
  const int tibia = add_bone(asf, "tibia", femur, {0, -1, 0}, 7.7, {0, 0, 20}, {Dof::rx});
  add_bone(asf, "foot", tibia, {0, 0, 1}, 2.0, {-90, 0, 20}, {Dof::rx, Dof::rz});
  const std::vector<BoneLengthScale> scales{{"femur", 0.6}, {"tibia", 0.1}};
  const Skeleton original(asf);
  const Skeleton scaled(scale_bone_lengths(asf, scales));
  std::mt19937 random(3);
  std::uniform_real_distribution<double> angle(-120.0, 120.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> channels(original.channel_count());
    for (double& value : channels) value = angle(random);
    std::vector<LocalPose> original_local(original.bone_count()), scaled_local(scaled.bone_count());
    ASSERT_TRUE((DofsToLocalJob{&original, channels, AngleUnit::degrees, original_local}.Run()));
    ASSERT_TRUE((DofsToLocalJob{&scaled, channels, AngleUnit::degrees, scaled_local}.Run()));
    const auto world = world_pose(scaled, channels);
    const auto original_world = world_pose(original, channels);
    for (std::size_t b = 1; b < scaled.bone_count(); ++b) {
      const double expected = scaled.bone(b).length * glm::length(scaled.bone(b).direction);
      EXPECT_NEAR(glm::distance(world[b].tip, world[b].origin), expected, 1e-12)
          << scaled.bone_name(b);
      EXPECT_EQ(scaled_local[b].rotation, original_local[b].rotation)
          << "joint angle of " << scaled.bone_name(b);
      EXPECT_EQ(world[b].rotation, original_world[b].rotation);
    }
    EXPECT_NEAR(scaled.bone(static_cast<std::size_t>(femur)).length, 4.5, 1e-15);
    EXPECT_NEAR(scaled.bone(static_cast<std::size_t>(tibia)).length, 0.77, 1e-15);
    // The femur's tip moved: a scaled leg really is shorter.
    EXPECT_GT(glm::distance(world[static_cast<std::size_t>(femur)].tip,
                            original_world[static_cast<std::size_t>(femur)].tip),
              1.0);
  }
}

}  // namespace
}  // namespace mocap::motion::test
