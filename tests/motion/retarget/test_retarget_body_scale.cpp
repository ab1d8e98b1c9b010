// Scaling arms and spine as well as legs (scale_body_lengths) and retargeting onto the result:
// exactly the named bones change, by their part's factor; the retarget corrects the legs only,
// so arms and spine change where the upper body is, never the motion, the root or the pins.

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/synth.hpp"
#include "shared_data.hpp"

namespace mocap::motion::test {
namespace {

constexpr BodyScale kLegsArmsSpine{.legs = 0.6, .arms = 0.7, .spine = 1.3};
constexpr double kPlantedSlide = 1e-6;  // units: what a planted foot may slide

// Every bone of `scaled` has the source's length times its part's factor (exactly: one
// multiplication) and every other bone the source's own; nothing but lengths changes.
void expect_scaled_lengths(const AsfSkeleton& source, const AsfSkeleton& scaled,
                           const BodyScale& scale) {
  std::set<std::string> legs{"lfemur", "ltibia", "rfemur", "rtibia"};
  const std::vector<std::string> arm_names = cmu_arm_bone_names();
  const std::vector<std::string> spine_names = cmu_spine_bone_names();
  const std::set<std::string> arms(arm_names.begin(), arm_names.end());
  const std::set<std::string> spine(spine_names.begin(), spine_names.end());
  ASSERT_EQ(scaled.bones.size(), source.bones.size());
  std::size_t changed = 0;
  for (std::size_t b = 0; b < source.bones.size(); ++b) {
    const AsfBone& from = source.bones[b];
    const AsfBone& to = scaled.bones[b];
    SCOPED_TRACE(from.name);
    const double factor = legs.contains(from.name)    ? scale.legs
                          : arms.contains(from.name)  ? scale.arms
                          : spine.contains(from.name) ? scale.spine
                                                      : 1.0;
    EXPECT_EQ(to.length, from.length * factor);
    changed += to.length != from.length ? 1 : 0;
    EXPECT_EQ(to.name, from.name);
    EXPECT_EQ(to.direction, from.direction);
    EXPECT_EQ(to.dofs, from.dofs);
    EXPECT_EQ(to.parent, from.parent);
  }
  EXPECT_EQ(scaled.root.position, source.root.position);
  // Legs, arms and spine: 4 + 4 + 5 bones, each of them really changed.
  EXPECT_EQ(changed, (scale.legs != 1.0 ? 4u : 0u) + (scale.arms != 1.0 ? 4u : 0u) +
                         (scale.spine != 1.0 ? 5u : 0u));
}

// World positions of every bone at the zero pose.
std::vector<WorldPose> zero_pose(const Skeleton& skeleton) {
  const std::vector<double> zeros(skeleton.channel_count(), 0.0);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  DofsToLocalJob{.skeleton = &skeleton, .channels = zeros, .output = local}.Run();
  LocalToWorldJob{.skeleton = &skeleton, .input = local, .output = world}.Run();
  return world;
}

double max_slide_after(const RetargetResult& result) {
  double worst = 0.0;
  for (const ContactReport& report : result.reports) worst = std::max(worst, report.slide_after);
  return worst;
}

std::size_t unreachable_frames(const RetargetResult& result) {
  std::size_t frames = 0;
  for (const ContactReport& report : result.reports) frames += report.unreachable_frames.size();
  return frames;
}

// The retarget onto legs, arms and spine scaled is the retarget onto the legs alone: the same
// root scale, the same channels bit for bit (so the same pins, slides and floor figures).
void expect_same_motion(const RetargetResult& with_upper_body, const RetargetResult& legs_only) {
  EXPECT_EQ(with_upper_body.root_scale, legs_only.root_scale);
  EXPECT_EQ(with_upper_body.target_hip_height, legs_only.target_hip_height);
  ASSERT_EQ(with_upper_body.motion.values.size(), legs_only.motion.values.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < legs_only.motion.values.size(); ++i)
    differing += with_upper_body.motion.values[i] != legs_only.motion.values[i] ? 1 : 0;
  EXPECT_EQ(differing, 0u) << "channel values differ from the legs-only retarget";
  ASSERT_EQ(with_upper_body.reports.size(), legs_only.reports.size());
  for (std::size_t i = 0; i < legs_only.reports.size(); ++i) {
    EXPECT_EQ(with_upper_body.reports[i].slide_after, legs_only.reports[i].slide_after);
    EXPECT_EQ(with_upper_body.reports[i].max_pin_error, legs_only.reports[i].max_pin_error);
  }
  EXPECT_EQ(with_upper_body.ground.penetration, legs_only.ground.penetration);
  EXPECT_EQ(with_upper_body.ground.plant_slide, legs_only.ground.plant_slide);
}

TEST(RetargetBodyScale, ScalesExactlyTheNamedBones) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  expect_scaled_lengths(asf, scale_body_lengths(asf, kLegsArmsSpine), kLegsArmsSpine);
  expect_scaled_lengths(asf, scale_body_lengths(asf, {.arms = 0.5}), {.arms = 0.5});
  expect_scaled_lengths(asf, scale_body_lengths(asf, {.spine = 2.0}), {.spine = 2.0});
  // The legs part is scale_leg_lengths.
  const AsfSkeleton legs = scale_body_lengths(asf, {.legs = 0.3});
  const AsfSkeleton by_leg_lengths = scale_leg_lengths(asf, 0.3, 0.3);
  for (std::size_t b = 0; b < asf.bones.size(); ++b)
    EXPECT_EQ(legs.bones[b].length, by_leg_lengths.bones[b].length) << asf.bones[b].name;
  // What the JSON report lists: every changed bone once, with its factor.
  const std::vector<BoneLengthScale> bones = body_scale_bones(asf, kLegsArmsSpine);
  ASSERT_EQ(bones.size(), 13u);
  for (const BoneLengthScale& bone : bones) {
    const int index = asf.find_bone(bone.bone);
    ASSERT_GE(index, 0) << bone.bone;
    EXPECT_EQ(scale_body_lengths(asf, kLegsArmsSpine).bones[static_cast<std::size_t>(index)].length,
              asf.bones[static_cast<std::size_t>(index)].length * bone.factor);
  }
  EXPECT_TRUE(body_scale_bones(asf, {}).empty());
}

TEST(RetargetBodyScale, SpineMovesTheHeadNotTheHips) {
  // The root scale k follows the hip height (femur origins above the feet); the spine hangs
  // off the root above the hips, so it moves head and arms but leaves k as the legs make it.
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton legs_only(scale_body_lengths(asf, {.legs = 0.6}));
  const Skeleton all(scale_body_lengths(asf, kLegsArmsSpine));
  const auto legs = find_leg_bones(all, cmu_leg_bone_names());
  EXPECT_EQ(rest_heights(all, legs).hip, rest_heights(legs_only, legs).hip);
  EXPECT_EQ(rest_heights(all, legs).root, rest_heights(legs_only, legs).root);
  double spine_rise = 0.0;
  for (const std::string& name : cmu_spine_bone_names()) {
    const AsfBone& bone = asf.bones[static_cast<std::size_t>(asf.find_bone(name))];
    spine_rise += bone.length * bone.direction.y;
  }
  const auto head = static_cast<std::size_t>(asf.find_bone("head"));
  const double head_up = zero_pose(all)[head].tip.y - zero_pose(legs_only)[head].tip.y;
  EXPECT_NEAR(head_up, 0.3 * spine_rise, 1e-9);
  EXPECT_GT(head_up, 1.0);
}

TEST(RetargetBodyScale, BadFactorsAndMissingBonesAreRefused) {
  AsfSkeleton asf = make_synthetic_skeleton();
  const auto expect_refused = [&](const BodyScale& scale, const std::string& needle) {
    try {
      scale_body_lengths(asf, scale);
      ADD_FAILURE() << "accepted, expected an error naming '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_refused({.arms = -0.5}, "arms factor");
  expect_refused({.spine = std::numeric_limits<double>::quiet_NaN()}, "spine factor");
  expect_refused({.legs = std::numeric_limits<double>::infinity()}, "legs factor");
  asf.bones[static_cast<std::size_t>(asf.find_bone("lhumerus"))].name = "lupperarm";
  expect_refused({.arms = 0.7}, "lhumerus");
  // A part left at 1 need not exist.
  EXPECT_NO_THROW(scale_body_lengths(asf, {.legs = 0.6, .spine = 1.3}));
}

TEST(RetargetBodyScale, ArmsAndSpineLeaveTheLegRetargetAsItIs) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion walk = make_synthetic_motion(asf, SynthKind::walk, 2.0);
  const AsfSkeleton all = scale_body_lengths(asf, kLegsArmsSpine);
  expect_scaled_lengths(asf, all, kLegsArmsSpine);
  const RetargetResult result = retarget(asf, walk, all);
  const RetargetResult legs_only = retarget(asf, walk, scale_body_lengths(asf, {.legs = 0.6}));
  ASSERT_FALSE(result.reports.empty());
  EXPECT_LT(max_slide_after(result), kPlantedSlide);
  EXPECT_EQ(unreachable_frames(result), 0u);
  expect_same_motion(result, legs_only);
}

TEST(RetargetBodyScale, ArmsAndSpineAloneKeepTheSourceLegs) {
  // No leg changes: the feet are where retargeting onto the source itself puts them, which
  // removes the source's own slide and moves nothing else (root scale 1).
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion walk = make_synthetic_motion(asf, SynthKind::walk, 2.0);
  const RetargetResult result =
      retarget(asf, walk, scale_body_lengths(asf, {.arms = 0.7, .spine = 1.3}));
  const RetargetResult itself = retarget(asf, walk, asf);
  EXPECT_EQ(result.root_scale, 1.0);
  ASSERT_FALSE(result.reports.empty());
  for (const ContactReport& report : result.reports) {
    EXPECT_LE(report.slide_after, report.source_slide);
    EXPECT_LT(report.slide_after, kPlantedSlide);
  }
  EXPECT_LE(result.ground.plant_slide, result.ground.source_plant_slide);
  expect_same_motion(result, itself);
}

TEST(RetargetBodyScaleShared, CmuRunOnShortLegsLongSpineShortArms) {
  MOCAP_REQUIRE_SHARED_DATA();
  // 09_06 run: legs 0.6, arms 0.7, spine 1.3. The figures of docs/retargeting.md ("Arms and
  // spine").
  const AsfSkeleton asf = read_asf_file(mocap::test::shared_mocap("cmu_09/09-run.asf"));
  const AmcMotion run = read_amc_file(mocap::test::shared_mocap("cmu_09/09_06-run.amc"), asf);
  const AsfSkeleton all = scale_body_lengths(asf, kLegsArmsSpine);
  expect_scaled_lengths(asf, all, kLegsArmsSpine);
  const RetargetResult result = retarget(asf, run, all);
  const RetargetResult legs_only = retarget(asf, run, scale_body_lengths(asf, {.legs = 0.6}));
  const double mm = 25.4 / asf.units.length;
  std::printf(
      "09_06 legs 0.6 arms 0.7 spine 1.3: %zu contacts, max slide %.2g units (%.2g mm), "
      "penetration %.3f (%.1f mm), plant slide %.3f (source %.3f), root scale %.3f\n",
      result.reports.size(), max_slide_after(result), max_slide_after(result) * mm,
      result.ground.penetration, result.ground.penetration * mm, result.ground.plant_slide,
      result.ground.source_plant_slide, result.root_scale);
  ASSERT_FALSE(result.reports.empty());
  EXPECT_LT(max_slide_after(result), kPlantedSlide);
  EXPECT_EQ(unreachable_frames(result), 0u);
  expect_same_motion(result, legs_only);
}

}  // namespace
}  // namespace mocap::motion::test
