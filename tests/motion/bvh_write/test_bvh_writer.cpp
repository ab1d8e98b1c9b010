// write_bvh against the BVH format's own rules (a reference evaluation of the text, independent
// of parse_bvh): world joint positions of every frame, the channel layout, Euler angles at and
// near gimbal lock, continuity, names with spaces, translation and length dofs, bad input.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bvh_write_test_skeletons.hpp"
#include "bvh_write_test_support.hpp"
#include "mocap/motion/bvh_writer.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion::test {
namespace {

// Largest distance of a BVH joint (or End Site) from the pose's joint position, over frames.
double max_bvh_error(const Skeleton& skeleton, const std::vector<LocalPose>& local,
                     const BvhWorld& bvh) {
  const std::vector<JointPositions> expected =
      joint_positions(skeleton, world_poses(skeleton, local));
  EXPECT_EQ(bvh.joints.size(), expected.size());
  double worst = 0.0;
  for (std::size_t f = 0; f < expected.size() && f < bvh.joints.size(); ++f) {
    for (const auto& [name, origin] : expected[f].origins) {
      const auto joint = bvh.joints[f].find(name);
      if (joint == bvh.joints[f].end()) {
        ADD_FAILURE() << "no BVH joint '" << name << "'";
        return INFINITY;
      }
      worst = std::max(worst, glm::distance(joint->second, origin));
    }
    for (const auto& [name, tip] : expected[f].leaf_tips) {
      const auto end = bvh.end_sites[f].find(name);
      const auto tip_joint = bvh.joints[f].find(name + ".tip");
      if (end == bvh.end_sites[f].end() && tip_joint == bvh.joints[f].end()) {
        ADD_FAILURE() << "no End Site or tip joint for leaf '" << name << "'";
        return INFINITY;
      }
      const glm::dvec3 written = end != bvh.end_sites[f].end() ? end->second : tip_joint->second;
      worst = std::max(worst, glm::distance(written, tip));
    }
  }
  return worst;
}

glm::dquat to_quaternion(const glm::dvec3& degrees) {
  return euler_rotation(degrees * (M_PI / 180.0), kAxisOrderXYZ);  // Rz Ry Rx
}

double rotation_distance(const glm::dquat& a, const glm::dquat& b) {
  return std::min(glm::length(a - b), glm::length(a + b));
}

TEST(BvhWriter, SyntheticRunReproducesEveryJointAtEveryFrame) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::run, 1.0, 120.0);
  const Skeleton skeleton(asf);
  const std::vector<LocalPose> local = local_poses(skeleton, motion);
  const std::string text = write_bvh(skeleton, local, 1.0 / 120.0);

  EXPECT_NE(text.find("ROOT root\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition "
                      "Zrotation Yrotation Xrotation\n"),
            std::string::npos)
      << text.substr(0, 300);
  EXPECT_NE(text.find("\nFrames: 120\nFrame Time: 0.008333333333333333\n"), std::string::npos);
  // No translation dofs below the root: rotation channels only on every joint.
  EXPECT_EQ(text.find("CHANNELS 6", text.find("JOINT")), std::string::npos);
  const BvhWorld bvh = evaluate_bvh_text(text);
  ASSERT_EQ(bvh.joints.size(), 120u);
  EXPECT_EQ(bvh.joints[0].size(), skeleton.bone_count());
  EXPECT_LT(max_bvh_error(skeleton, local, bvh), 1e-9 * skeleton_size(skeleton));
}

TEST(BvhWriter, TranslationAndLengthDofsBecomePositionChannelsAndTipJoints) {
  const AsfSkeleton asf = dof_rich_skeleton();
  const Skeleton skeleton(asf);
  const AmcMotion motion = wavy_motion(asf, 90);
  const std::vector<LocalPose> local = local_poses(skeleton, motion);
  const std::string text = write_bvh(skeleton, local, 0.01);
  // "left hand" has tx (position channels), its own varying `l` (a tip joint); "right hand"
  // follows the varying `l` of its parent... and has a constant `l` itself (an End Site).
  EXPECT_NE(text.find("JOINT left hand\n\t\t\t{\n\t\t\t\tOFFSET 3 0 0\n\t\t\t\tCHANNELS 6 "),
            std::string::npos)
      << text.substr(0, 1500);
  EXPECT_NE(text.find("JOINT left hand.tip\n"), std::string::npos);
  EXPECT_EQ(text.find("JOINT right hand.tip\n"), std::string::npos);
  EXPECT_NE(text.find("JOINT leg\n\t{\n\t\tOFFSET 0 0 0\n\t\tCHANNELS 3 "), std::string::npos);
  const BvhWorld bvh = evaluate_bvh_text(text);
  EXPECT_LT(max_bvh_error(skeleton, local, bvh), 1e-9 * skeleton_size(skeleton));
}

TEST(BvhWriter, NamesWithSpacesAreWrittenWhole) {
  const AsfSkeleton asf = dof_rich_skeleton();
  const Skeleton skeleton(asf);
  const std::vector<LocalPose> local = local_poses(skeleton, wavy_motion(asf, 2));
  const std::string text = write_bvh(skeleton, local, 0.01);
  EXPECT_NE(text.find("\tJOINT left  arm\n"), std::string::npos);
  const BvhWorld bvh = evaluate_bvh_text(text);
  EXPECT_EQ(bvh.joints[0].count("left  arm"), 1u);
  EXPECT_EQ(bvh.joints[0].count("right hand"), 1u);
}

TEST(BvhWriter, EulerAnglesReproduceTheRotation) {
  for (int i = 0; i < 2000; ++i) {
    const glm::dvec3 degrees(std::fmod(i * 37.3, 360.0) - 180.0, std::fmod(i * 11.9, 180.0) - 90.0,
                             std::fmod(i * 73.1, 360.0) - 180.0);
    const glm::dquat q = to_quaternion(degrees);
    const glm::dvec3 angles = zyx_euler_degrees(q);
    EXPECT_LE(std::abs(angles.y), 90.0 + 1e-12);
    EXPECT_LT(rotation_distance(to_quaternion(angles), q), 1e-14) << i;
  }
}

TEST(BvhWriter, GimbalLockKeepsXAndPutsTheRestInZ) {
  for (const double y : {90.0, -90.0}) {
    std::optional<glm::dvec3> previous = glm::dvec3(25.0, y, 0.0);
    for (int f = 0; f < 50; ++f) {
      // At the lock only x - z (y = 90) or x + z (y = -90) is defined.
      const glm::dquat q = to_quaternion(glm::dvec3(10.0 + 7.0 * f, y, -40.0 + 3.0 * f));
      const glm::dvec3 angles = zyx_euler_degrees(q, previous);
      EXPECT_EQ(angles.x, 25.0) << "frame " << f;
      EXPECT_NEAR(angles.y, y, 1e-6);
      EXPECT_LT(rotation_distance(to_quaternion(angles), q), 1e-14) << "frame " << f;
      previous = angles;
    }
    // Without a previous frame: x = 0.
    EXPECT_EQ(zyx_euler_degrees(to_quaternion(glm::dvec3(30.0, y, 50.0))).x, 0.0);
  }
}

TEST(BvhWriter, AnglesStayContinuousThroughTheLockAndAcrossFullTurns) {
  // Y sweeps through +90 and back while X and Z spin: the unwrapped curves never jump.
  std::optional<glm::dvec3> previous;
  glm::dvec3 last{0.0};
  for (int f = 0; f <= 400; ++f) {
    const double t = f / 400.0;
    const glm::dvec3 truth(720.0 * t, 60.0 + 40.0 * std::sin(2.0 * M_PI * t), -540.0 * t);
    const glm::dquat q = to_quaternion(truth);
    const glm::dvec3 angles = zyx_euler_degrees(q, previous);
    EXPECT_LT(rotation_distance(to_quaternion(angles), q), 1e-12) << "frame " << f;
    if (previous) {
      // Away from the lock the steps are the truth's (a few degrees); near it the decomposition
      // turns faster but never by a jump.
      EXPECT_LT(glm::length(angles - *previous), 60.0) << "frame " << f;
    }
    previous = angles;
    last = angles;
  }
  // Whole turns accumulated instead of wrapping back.
  EXPECT_GT(std::abs(last.x - last.z), 360.0);
}

TEST(BvhWriter, ExactLockFramesInAClipAreWrittenExactly) {
  AsfSkeleton asf = dof_rich_skeleton();
  asf.root.orientation = glm::dvec3(0.0);
  asf.bones[1].axis = glm::dvec3(0.0);  // spine: local rotation = Rz Ry Rx of its dofs
  const Skeleton skeleton(asf);
  AmcMotion motion = wavy_motion(asf, 30);
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    double* frame = motion.values.data() + f * motion.channels_per_frame;
    frame[4] = 90.0;                              // root ry: exactly locked
    frame[motion.channel_offset[1] + 1] = -90.0;  // spine ry
  }
  const std::vector<LocalPose> local = local_poses(skeleton, motion);
  const BvhWorld bvh = evaluate_bvh_text(write_bvh(skeleton, local, 0.01));
  EXPECT_LT(max_bvh_error(skeleton, local, bvh), 1e-9 * skeleton_size(skeleton));
}

TEST(BvhWriter, RefusesWhatBvhCannotHold) {
  const AsfSkeleton asf = dof_rich_skeleton();
  const Skeleton skeleton(asf);
  const std::vector<LocalPose> local = local_poses(skeleton, wavy_motion(asf, 2));
  EXPECT_THROW(write_bvh(skeleton, {}, 0.01), std::invalid_argument);
  EXPECT_THROW(write_bvh(skeleton, std::span(local).first(local.size() - 1), 0.01),
               std::invalid_argument);
  EXPECT_THROW(write_bvh(skeleton, local, 0.0), std::invalid_argument);
  EXPECT_THROW(write_bvh(skeleton, local, NAN), std::invalid_argument);
  std::vector<LocalPose> broken = local;
  broken[3].translation.y = NAN;
  try {
    write_bvh(skeleton, broken, 0.01);
    ADD_FAILURE() << "a NaN pose was written";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frame 0, bone '"), std::string::npos) << e.what();
  }
  for (const char* name : {" lead", "trail\t", "two\nlines", ""}) {
    AsfSkeleton renamed = asf;
    renamed.bones[2].name = name;
    const Skeleton bad(renamed);
    try {
      write_bvh(bad, local, 0.01);
      ADD_FAILURE() << "name '" << name << "' was written";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("bone 2 name"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mocap::motion::test
