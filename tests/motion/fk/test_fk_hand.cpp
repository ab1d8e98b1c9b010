// Forward kinematics on tiny skeletons, checked against results worked out by hand.

#include <random>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include "fk_test_helpers.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::test {
namespace {

constexpr double kTolerance = 1e-12;
const glm::dvec3 kX(1, 0, 0), kY(0, 1, 0), kZ(0, 0, 1);

// The handout's example: axis 0 90 0 and "HEAD -90 0 0" is a 90 degree turn about z.
TEST(FkHand, HandoutHeadExampleIsNinetyDegreesAboutZ) {
  AsfSkeleton asf = make_skeleton();
  add_bone(asf, "head", 0, kX, 2.0, {0, 90, 0}, {Dof::rx, Dof::ry, Dof::rz});
  const Skeleton skeleton(asf);
  const std::vector<double> channels{0, 0, 0, 0, 0, 0, -90, 0, 0};
  std::vector<LocalPose> local(2);
  ASSERT_TRUE((DofsToLocalJob{&skeleton, channels, AngleUnit::degrees, local}.Run()));
  expect_near(local[1].rotation * kX, kY, kTolerance, "x under head rotation");
  expect_near(local[1].rotation * kY, -kX, kTolerance, "y under head rotation");
  expect_near(local[1].rotation * kZ, kZ, kTolerance, "z under head rotation");
  const auto world = world_pose(skeleton, channels);
  expect_near(world[1].tip, {0, 2, 0}, kTolerance, "head tip");
}

TEST(FkHand, ChainOfZRotationsWithRootTranslation) {
  AsfSkeleton asf = make_skeleton();
  asf.root.position = {1, 2, 3};
  const int upper = add_bone(asf, "upper", 0, kX, 1.0, {}, {Dof::rz});
  add_bone(asf, "lower", upper, kX, 2.0, {}, {Dof::rz});
  const Skeleton skeleton(asf);
  const std::vector<double> channels{10, 20, 30, 0, 0, 0, 90, 90};
  const auto world = world_pose(skeleton, channels);
  expect_near(world[0].origin, {11, 22, 33}, kTolerance, "root origin");
  expect_near(world[0].tip, {11, 22, 33}, kTolerance, "root tip");
  expect_near(world[1].origin, {11, 22, 33}, kTolerance, "upper origin");
  expect_near(world[1].tip, {11, 23, 33}, kTolerance, "upper tip");
  expect_near(world[2].origin, {11, 23, 33}, kTolerance, "lower origin");
  expect_near(world[2].tip, {9, 23, 33}, kTolerance, "lower tip");
}

// L's order decides which world axis the bone's rx turns about: XYZ gives L x = Rz Rx x = y,
// ZYX gives L x = Rx Rz x = z.
TEST(FkHand, AxisOrderOfBoneAxisLine) {
  for (const auto& [order, expected_tip] :
       {std::pair{AxisOrder{'X', 'Y', 'Z'}, glm::dvec3(0, 0, -3)},
        std::pair{AxisOrder{'Z', 'Y', 'X'}, glm::dvec3(0, 3, 0)}}) {
    AsfSkeleton asf = make_skeleton();
    add_bone(asf, "bone", 0, kX, 3.0, {90, 0, 90}, {Dof::rx}, order);
    const Skeleton skeleton(asf);
    const std::vector<double> channels{0, 0, 0, 0, 0, 0, 90};
    const auto world = world_pose(skeleton, channels);
    expect_near(world[1].tip, expected_tip, kTolerance,
                std::string("tip with axis order ") + std::string(order.begin(), order.end()));
  }
}

// "dof rz rx": rz is applied first (rightmost), so R = Rx Rz and x -> y -> z.
TEST(FkHand, DofOrderOtherThanXYZ) {
  AsfSkeleton asf = make_skeleton();
  add_bone(asf, "zx", 0, kX, 1.0, {}, {Dof::rz, Dof::rx});
  add_bone(asf, "xz", 0, kX, 1.0, {}, {Dof::rx, Dof::rz});
  add_bone(asf, "yzx", 0, kX, 1.0, {}, {Dof::ry, Dof::rz, Dof::rx});
  const Skeleton skeleton(asf);
  const std::vector<double> channels{0, 0, 0, 0, 0, 0, 90, 90, 90, 90, 0, 90, 90};
  const auto world = world_pose(skeleton, channels);
  expect_near(world[1].tip, kZ, kTolerance, "rz then rx");
  expect_near(world[2].tip, kY, kTolerance, "rx then rz");
  expect_near(world[3].tip, kZ, kTolerance, "ry(0) then rz then rx");
}

// Root rotation channels compose in the root's axis order, after the orientation line.
TEST(FkHand, RootAxisOrderAndOrientation) {
  for (const auto& [order, expected_tip] :
       {std::pair{AxisOrder{'X', 'Y', 'Z'}, glm::dvec3(0, 1, 0)},
        std::pair{AxisOrder{'Z', 'Y', 'X'}, glm::dvec3(0, 0, 1)}}) {
    AsfSkeleton asf = make_skeleton();
    asf.bones[0].axis_order = order;
    add_bone(asf, "bone", 0, kX, 1.0);
    const Skeleton skeleton(asf);
    const std::vector<double> channels{0, 0, 0, 90, 0, 90};
    const auto world = world_pose(skeleton, channels);
    expect_near(world[1].tip, expected_tip, kTolerance,
                std::string("root order ") + std::string(order.begin(), order.end()));
  }
  // orientation rx 90 is applied after the rz 90 channel: x -> y -> z.
  AsfSkeleton asf = make_skeleton();
  asf.root.orientation = {90, 0, 0};
  add_bone(asf, "bone", 0, kX, 1.0);
  const Skeleton skeleton(asf);
  const std::vector<double> channels{0, 0, 0, 0, 0, 90};
  expect_near(world_pose(skeleton, channels)[1].tip, kZ, kTolerance, "orientation then channels");
}

TEST(FkHand, BonedataOutOfTopologicalOrder) {
  AsfSkeleton shuffled = make_skeleton();
  // Child listed before its parent.
  add_bone(shuffled, "hand", 2, kX, 1.0, {}, {Dof::rz});
  add_bone(shuffled, "arm", 0, kY, 2.0, {}, {Dof::rz});
  AsfSkeleton ordered = make_skeleton();
  add_bone(ordered, "arm", 0, kY, 2.0, {}, {Dof::rz});
  add_bone(ordered, "hand", 1, kX, 1.0, {}, {Dof::rz});
  const Skeleton shuffled_skeleton(shuffled);
  const Skeleton ordered_skeleton(ordered);
  EXPECT_EQ(std::vector<int>(shuffled_skeleton.evaluation_order().begin(),
                             shuffled_skeleton.evaluation_order().end()),
            (std::vector<int>{0, 2, 1}));
  const auto shuffled_world =
      world_pose(shuffled_skeleton, std::vector<double>{0, 0, 0, 0, 0, 0, 90, -90});
  const auto ordered_world =
      world_pose(ordered_skeleton, std::vector<double>{0, 0, 0, 0, 0, 0, -90, 90});
  // arm: rz -90 turns y to x, so its tip is (2,0,0); hand then turns back: x -> x.
  expect_near(shuffled_world[2].tip, {2, 0, 0}, kTolerance, "arm tip");
  expect_near(shuffled_world[1].tip, {3, 0, 0}, kTolerance, "hand tip");
  expect_near(shuffled_world[1].tip, ordered_world[2].tip, kTolerance, "hand tip vs ordered");
}

// Translation dofs move the joint along the bone's axis frame, unrotated by its own rotation
// dofs; `l` lengthens the bone, moving its tip and its children.
TEST(FkHand, TranslationAndLengthDofsOnNonRootBones) {
  AsfSkeleton asf = make_skeleton();
  const int slider = add_bone(asf, "slider", 0, kX, 1.0, {0, 0, 90}, {Dof::tx, Dof::rx, Dof::l});
  add_bone(asf, "child", slider, kX, 1.0);
  const Skeleton skeleton(asf);
  // tx 0.5 along L x = y; rx 90 about L x = y turns x to -z; l 2 makes the bone 3 long.
  const std::vector<double> channels{0, 0, 0, 0, 0, 0, 0.5, 90, 2.0};
  const auto world = world_pose(skeleton, channels);
  expect_near(world[1].origin, {0, 0.5, 0}, kTolerance, "slider origin");
  expect_near(world[1].tip, {0, 0.5, -3}, kTolerance, "slider tip");
  expect_near(world[2].origin, {0, 0.5, -3}, kTolerance, "child origin");
  expect_near(world[2].tip, {0, 0.5, -4}, kTolerance, "child tip");
}

TEST(FkHand, RadianUnitsInSkeletonAndMotion) {
  AsfSkeleton asf = make_skeleton(AngleUnit::radians);
  add_bone(asf, "head", 0, kX, 2.0, {0, std::numbers::pi / 2, 0}, {Dof::rx, Dof::ry, Dof::rz});
  const Skeleton skeleton(asf);
  const std::vector<double> channels{0, 0, 0, 0, 0, 0, -std::numbers::pi / 2, 0, 0};
  expect_near(world_pose(skeleton, channels, AngleUnit::radians)[1].tip, {0, 2, 0}, kTolerance,
              "head tip in radians");
}

// Random skeletons (random axes, orders, dof lists, parents) against the matrix reference.
TEST(FkHand, MatchesMatrixReferenceOnRandomSkeletons) {
  std::mt19937 random(12345);
  std::uniform_real_distribution<double> angle(-180.0, 180.0);
  std::uniform_real_distribution<double> coordinate(-2.0, 2.0);
  const std::vector<AxisOrder> orders{{'X', 'Y', 'Z'}, {'X', 'Z', 'Y'}, {'Y', 'X', 'Z'},
                                      {'Y', 'Z', 'X'}, {'Z', 'X', 'Y'}, {'Z', 'Y', 'X'}};
  const std::vector<Dof> all_dofs{Dof::rx, Dof::ry, Dof::rz, Dof::tx, Dof::ty, Dof::tz, Dof::l};
  for (int trial = 0; trial < 50; ++trial) {
    AsfSkeleton asf = make_skeleton();
    asf.root.position = {coordinate(random), coordinate(random), coordinate(random)};
    asf.root.orientation = {angle(random), angle(random), angle(random)};
    asf.bones[0].axis_order = orders[random() % orders.size()];
    for (int b = 1; b < 8; ++b) {
      std::vector<Dof> dofs;
      for (std::size_t k = random() % 5; k > 0; --k)
        dofs.push_back(all_dofs[random() % all_dofs.size()]);
      add_bone(
          asf, "b" + std::to_string(b), static_cast<int>(random() % static_cast<unsigned>(b)),
          glm::normalize(glm::dvec3(coordinate(random), coordinate(random), coordinate(random))),
          1.0 + coordinate(random) / 4, {angle(random), angle(random), angle(random)}, dofs,
          orders[random() % orders.size()]);
    }
    const Skeleton skeleton(asf);
    std::vector<double> channels(skeleton.channel_count());
    for (std::size_t c = 0; c < channels.size(); ++c)
      channels[c] = skeleton.channel_dofs()[c] <= Dof::rz ? angle(random) : coordinate(random) / 4;
    const auto world = world_pose(skeleton, channels);
    const ReferencePose reference = reference_fk(asf, channels, AngleUnit::degrees);
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
      const std::string what = "trial " + std::to_string(trial) + " bone " + std::to_string(b);
      expect_near(world[b].tip, reference.tips[b], kTolerance, what + " tip");
      expect_near(world[b].origin, glm::dvec3(reference.world[b][3]), kTolerance, what + " origin");
      const glm::dmat3 rotation = glm::mat3_cast(world[b].rotation);
      for (int column = 0; column < 3; ++column)
        expect_near(rotation[column], glm::dvec3(reference.world[b][column]), kTolerance,
                    what + " rotation column " + std::to_string(column));
    }
  }
}

}  // namespace
}  // namespace mocap::motion::test
