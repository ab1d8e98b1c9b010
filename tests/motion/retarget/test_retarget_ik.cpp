// Two-bone IK: dof fitting, the knee hinge, softening near full extension, whole-leg solves.

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "mocap/motion/rotation.hpp"
#include "mocap/motion/synth.hpp"
#include "mocap/motion/two_bone_ik.hpp"

namespace mocap::motion::test {
namespace {

double rotation_angle(const glm::dquat& a, const glm::dquat& b) {
  return 2.0 * std::acos(std::min(1.0, std::abs(glm::dot(a, b))));
}

TEST(RetargetIk, FitDofAnglesRecoversThreeDofRotations) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2);
  const glm::dquat axis = euler_rotation({0.0, 0.0, 0.35}, kAxisOrderXYZ);
  const std::vector<int> axes{0, 1, 2};
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<double> truth{angle(random), angle(random), angle(random)};
    const glm::dquat target = dof_rotation(axis, axes, truth);
    std::vector<double> start{truth[0] + 0.2, truth[1] - 0.2, truth[2] + 0.1};
    const DofFitResult fit = fit_dof_angles(axis, axes, target, start);
    EXPECT_LT(fit.residual, 1e-12);
    EXPECT_FALSE(fit.limited);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(start[k], truth[k], 1e-9);
  }
}

TEST(RetargetIk, FitDofAnglesProjectsOntoFewerDofsAndRespectsLimits) {
  const glm::dquat axis(1.0, 0.0, 0.0, 0.0);
  const std::vector<int> axes{0, 2};  // rx rz: a ry component cannot be followed
  const glm::dquat target = euler_rotation({0.3, 0.2, -0.1}, kAxisOrderXYZ);
  std::vector<double> radians{0.0, 0.0};
  const DofFitResult free = fit_dof_angles(axis, axes, target, radians);
  EXPECT_GT(free.residual, 0.1);
  EXPECT_LT(free.residual, 0.25);  // ~the 0.2 rad of ry that no dof can follow
  const std::vector<AngleRange> ranges{{-0.1, 0.1}, {-1.0, 1.0}};
  std::vector<double> limited{0.0, 0.0};
  const DofFitResult bounded = fit_dof_angles(axis, axes, target, limited, ranges);
  EXPECT_TRUE(bounded.limited);
  EXPECT_LE(limited[0], 0.1);
  EXPECT_TRUE(std::isfinite(bounded.residual));
}

KneeHinge straight_leg() {
  KneeHinge hinge;
  hinge.femur = {0.0, -4.0, 0.0};
  hinge.tibia = {0.0, -3.0, 0.0};
  hinge.hinge_axis = {1.0, 0.0, 0.0};
  hinge.range = {-0.2, 2.8};
  return hinge;
}

TEST(RetargetIk, KneeReachesEveryDistanceWithinReachAndKeepsItsSide) {
  const KneeHinge hinge = straight_leg();
  EXPECT_NEAR(hinge.max_reach(), 7.0, 1e-12);
  for (double d = 2.0; d < 6.8; d += 0.1) {  // folded fully (2.8 rad) it is ~1.55
    const KneeSolution s = solve_knee(hinge, d, 0.5, 0.0);
    EXPECT_NEAR(s.distance, d, 1e-9) << d;
    EXPECT_GT(s.angle, 0.0) << "bent to the other side at " << d;
    EXPECT_FALSE(s.limited);
  }
  // A knee bent slightly backwards stays backwards as long as its range allows it.
  const KneeSolution back = solve_knee(hinge, 6.99, -0.01, 0.0);
  EXPECT_LT(back.angle, 0.0);
  // Too close: the range stops it (folded only to 2.8 rad), reported, finite.
  const KneeSolution folded = solve_knee(hinge, 0.5, 1.0, 0.0);
  EXPECT_TRUE(folded.limited);
  EXPECT_NEAR(folded.angle, 2.8, 1e-12);
}

TEST(RetargetIk, SofteningRemovesTheKneePop) {
  const KneeHinge hinge = straight_leg();
  const double softness = 0.1;
  double previous_angle = NAN;
  double worst_jump = 0.0;
  // Targets sweep through full extension and beyond: without softening dtheta/dd -> infinity.
  for (double d = 6.5; d <= 7.5; d += 0.001) {
    const KneeSolution s = solve_knee(hinge, d, 0.3, softness);
    ASSERT_TRUE(std::isfinite(s.angle));
    EXPECT_LT(s.distance, 7.0);  // never fully straight
    if (!std::isnan(previous_angle)) worst_jump = std::max(worst_jump, previous_angle - s.angle);
    previous_angle = s.angle;
  }
  double hard_jump = 0.0;
  previous_angle = NAN;
  for (double d = 6.5; d <= 7.5; d += 0.001) {
    const KneeSolution s = solve_knee(hinge, d, 0.3, 0.0);
    if (!std::isnan(previous_angle)) hard_jump = std::max(hard_jump, previous_angle - s.angle);
    previous_angle = s.angle;
  }
  EXPECT_LT(worst_jump, 0.25 * hard_jump);
  EXPECT_LT(worst_jump, 0.01);
  // Identity below the soft zone, C1 at its start.
  EXPECT_DOUBLE_EQ(soften_reach(6.8, 7.0, 0.1), 6.8);
  EXPECT_NEAR(soften_reach(6.9 + 1e-6, 7.0, 0.1) - soften_reach(6.9, 7.0, 0.1), 1e-6, 1e-10);
}

TEST(RetargetIk, LegSolveReachesTargetsAndKeepsTheFootOrientation) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const auto legs = find_leg_bones(skeleton, cmu_leg_bone_names());
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 1.0);
  LegIk ik(asf, skeleton, legs[0], motion.angle);
  std::mt19937 random(11);
  std::uniform_real_distribution<double> offset(-1.5, 1.5);
  int solved = 0;
  for (std::size_t f = 0; f < motion.frame_count; f += 10) {
    const std::vector<double> source(motion.frame(f).begin(), motion.frame(f).end());
    std::vector<double> channels = source;
    const auto world = ik.world(channels);
    const glm::dquat foot_rotation = world[static_cast<std::size_t>(legs[0].foot)].rotation;
    const glm::dvec3 ball = world[static_cast<std::size_t>(legs[0].foot)].tip;
    const glm::dvec3 target = ball + glm::dvec3(offset(random), offset(random), offset(random));
    const LegIkResult result =
        ik.solve(channels, source, ContactPoint::ball, target, foot_rotation);
    for (const double v : channels) ASSERT_TRUE(std::isfinite(v));
    if (result.femur_limited || result.knee_limited || result.softened) continue;
    // Out of reach with the foot held, the foot turns about the pin (checked by the error only).
    const glm::dvec3 ankle = world[static_cast<std::size_t>(legs[0].foot)].origin;
    const glm::dvec3 hip = world[static_cast<std::size_t>(legs[0].femur)].origin;
    const bool foot_held = glm::distance(target - (ball - ankle), hip) < ik.soft_reach() - 0.02;
    ++solved;
    EXPECT_LT(result.error, 1e-6) << "frame " << f;
    const auto after = ik.world(channels);
    if (foot_held) {
      EXPECT_LT(
          rotation_angle(after[static_cast<std::size_t>(legs[0].foot)].rotation, foot_rotation),
          0.2);
    }
  }
  EXPECT_GE(solved, 5);
}

// A recorded stance on nearly straight legs (the backflip's knees are bent 3.5 and -2.5
// degrees), its pin and foot rotation the targets of a solve from the same pose with the knee
// bent further (as a blend of two poses starts), without a soft zone or reach margin (loop
// transitions), gives the recorded pose back: the knee is not held bent (at 1e-3 leg lengths
// inside the reach, as retargeting keeps it, a knee could not straighten past about 5 degrees).
TEST(RetargetIk, StraightLegPinnedWhereItStandsKeepsItsChannels) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const auto legs = find_leg_bones(skeleton, cmu_leg_bone_names());
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 1.0);
  LegIkOptions options;
  options.softness = 0.0;
  options.reach_margin = 0.0;
  const std::size_t knee = skeleton.bone(static_cast<std::size_t>(legs[0].tibia)).channel_offset;
  const auto foot = static_cast<std::size_t>(legs[0].foot);
  for (const double bend : {4.5, 3.5, 1.0, 0.0, -2.5}) {
    for (const ContactPoint pin : {ContactPoint::ball, ContactPoint::toe}) {
      LegIk ik(asf, skeleton, legs[0], motion.angle, options);
      std::vector<double> recorded(motion.frame(0).begin(), motion.frame(0).end());
      recorded[knee] = bend;
      const auto world = ik.world(recorded);
      const glm::dvec3 target = pin == ContactPoint::ball
                                    ? world[foot].tip
                                    : world[static_cast<std::size_t>(legs[0].toes)].tip;
      const glm::dquat foot_rotation = world[foot].rotation;
      std::vector<double> channels = recorded;
      channels[knee] = bend >= 0.0 ? bend + 8.0 : -9.0;
      const LegIkResult result = ik.solve(channels, recorded, pin, target, foot_rotation);
      EXPECT_LT(result.error, 1e-9) << bend;
      for (std::size_t c = 0; c < channels.size(); ++c)
        EXPECT_NEAR(channels[c], recorded[c], 1e-6) << "channel " << c << ", knee bent " << bend;
    }
  }
}

TEST(RetargetIk, UnreachableTargetGivesBestEffortNeverNan) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const auto legs = find_leg_bones(skeleton, cmu_leg_bone_names());
  LegIk ik(asf, skeleton, legs[1], AngleUnit::degrees);
  std::vector<double> channels(skeleton.channel_count(), 0.0);
  const std::vector<double> source = channels;
  const glm::dvec3 far(40.0, -30.0, 25.0);  // twice the leg length away
  const LegIkResult result =
      ik.solve(channels, source, ContactPoint::toe, far, glm::dquat(1.0, 0.0, 0.0, 0.0));
  for (const double v : channels) EXPECT_TRUE(std::isfinite(v));
  EXPECT_TRUE(std::isfinite(result.error));
  EXPECT_GT(result.error, 10.0);
  EXPECT_TRUE(result.softened || result.knee_limited || result.femur_limited);
}

TEST(RetargetIk, LeastChangeSolveSlidesAlongALimit) {
  // The foot starts at its rx limit and the targets need it there (they are the toe of poses
  // with the foot at that limit). The damped least squares holds a dof at its bound while its
  // step would push it further out and moves the others; plain clamping of the full step
  // stalls short of such targets.
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const auto legs = find_leg_bones(skeleton, cmu_leg_bone_names());
  LegIk ik(asf, skeleton, legs[0], AngleUnit::degrees);
  const AsfBone& foot = asf.bones[static_cast<std::size_t>(legs[0].foot)];
  ASSERT_EQ(foot.dofs.front(), Dof::rx);
  ASSERT_FALSE(foot.limits.empty());
  const std::size_t femur_rx =
      skeleton.bone(static_cast<std::size_t>(legs[0].femur)).channel_offset;
  const std::size_t knee = skeleton.bone(static_cast<std::size_t>(legs[0].tibia)).channel_offset;
  const std::size_t foot_rx = skeleton.bone(static_cast<std::size_t>(legs[0].foot)).channel_offset;
  const auto toes = static_cast<std::size_t>(legs[0].toes);
  const std::vector<double> source(skeleton.channel_count(), 0.0);
  std::mt19937 random(11);
  // Goals inside the femur (rx -160..20) and knee (-10..170) limits.
  std::uniform_real_distribution<double> hip(-40.0, 10.0), bend(20.0, 90.0), nudge(-8.0, 8.0);
  int reached = 0;
  const int trials = 40;
  for (int trial = 0; trial < trials; ++trial) {
    for (const double limit : {foot.limits[0].min, foot.limits[0].max}) {
      std::vector<double> goal(skeleton.channel_count(), 0.0);
      goal[femur_rx] = hip(random);
      goal[knee] = bend(random);
      goal[foot_rx] = limit;
      const glm::dvec3 target = ik.world(goal)[toes].tip;
      std::vector<double> channels = goal;
      channels[femur_rx] += nudge(random);
      channels[knee] += nudge(random);
      const LegIkResult result = ik.solve_least_change(channels, source, ContactPoint::toe, target);
      if (result.error < 1e-6 * ik.leg_length()) ++reached;
      EXPECT_GE(channels[foot_rx], foot.limits[0].min - 1e-9);
      EXPECT_LE(channels[foot_rx], foot.limits[0].max + 1e-9);
      for (const double v : channels) ASSERT_TRUE(std::isfinite(v));
    }
  }
  EXPECT_EQ(reached, 2 * trials);
}

TEST(RetargetIk, DegenerateLegIsRejectedByName) {
  AsfSkeleton asf = make_synthetic_skeleton();
  asf.bones[static_cast<std::size_t>(asf.find_bone("rtibia"))].length = 0.0;
  const Skeleton skeleton(asf);
  const auto legs = find_leg_bones(skeleton, cmu_leg_bone_names());
  try {
    LegIk ik(asf, skeleton, legs[1], AngleUnit::degrees);
    FAIL() << "zero-length tibia accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rtibia"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocap::motion::test
