// write_bvh -> parse_bvh -> forward kinematics: the world joint positions of what was written
// come back within 1e-6 of the skeleton's size at every frame (the bound; in fact to
// ~1e-12), with names, frame time, translation and length dofs and gimbal-lock frames.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bvh_write_test_skeletons.hpp"
#include "bvh_write_test_support.hpp"
#include "mocap/motion/bvh.hpp"
#include "mocap/motion/bvh_writer.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion::test {
namespace {

// Largest distance over frames of a joint position of the written poses from the read file's:
// every bone's origin against the same-named bone's, every leaf tip against the read bone's tip
// (or the origin of its "<leaf>.tip" joint when its length varies).
double max_round_trip_error(const Skeleton& skeleton, const std::vector<LocalPose>& local,
                            const BvhMotion& read) {
  const Skeleton read_skeleton(read.skeleton);
  const std::vector<WorldPose> read_world =
      world_poses(read_skeleton, local_poses(read_skeleton, read.motion));
  const std::vector<JointPositions> expected =
      joint_positions(skeleton, world_poses(skeleton, local));
  const std::size_t bones = read_skeleton.bone_count();
  EXPECT_EQ(read.motion.frame_count, expected.size());
  double worst = 0.0;
  for (std::size_t f = 0; f < expected.size() && f < read.motion.frame_count; ++f) {
    const auto pose = [&](const std::string& name) -> const WorldPose* {
      const int b = read_skeleton.find_bone(name);
      return b < 0 ? nullptr : &read_world[f * bones + static_cast<std::size_t>(b)];
    };
    for (const auto& [name, origin] : expected[f].origins) {
      const WorldPose* read_pose = pose(name);
      if (read_pose == nullptr) {
        ADD_FAILURE() << "bone '" << name << "' was not read back";
        return INFINITY;
      }
      worst = std::max(worst, glm::distance(read_pose->origin, origin));
    }
    for (const auto& [name, tip] : expected[f].leaf_tips) {
      const WorldPose* tip_joint = pose(name + ".tip");
      const glm::dvec3 read_tip = tip_joint != nullptr ? tip_joint->origin : pose(name)->tip;
      worst = std::max(worst, glm::distance(read_tip, tip));
    }
  }
  return worst;
}

TEST(BvhRoundTrip, SyntheticRunComesBackAtEveryFrame) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const std::vector<LocalPose> local =
      local_poses(skeleton, make_synthetic_motion(asf, SynthKind::run, 1.5, 120.0));
  const BvhMotion read = parse_bvh(write_bvh(skeleton, local, 1.0 / 120.0), "run.bvh");
  EXPECT_EQ(read.frame_time, 1.0 / 120.0);
  EXPECT_EQ(read.joints.size(), skeleton.bone_count());
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    EXPECT_NE(read.skeleton.find_bone(skeleton.bone_name(b)), -1) << skeleton.bone_name(b);
  EXPECT_LT(max_round_trip_error(skeleton, local, read), 1e-6 * skeleton_size(skeleton));
  EXPECT_LT(max_round_trip_error(skeleton, local, read), 1e-10 * skeleton_size(skeleton));
}

TEST(BvhRoundTrip, TranslationLengthDofsAndSpacedNamesComeBack) {
  const AsfSkeleton asf = dof_rich_skeleton();
  const Skeleton skeleton(asf);
  const std::vector<LocalPose> local = local_poses(skeleton, wavy_motion(asf, 60));
  const BvhMotion read = parse_bvh(write_bvh(skeleton, local, 0.02), "dofs.bvh");
  EXPECT_NE(read.skeleton.find_bone("left  arm"), -1);
  EXPECT_NE(read.skeleton.find_bone("right hand"), -1);
  EXPECT_NE(read.skeleton.find_bone("left hand.tip"), -1);
  EXPECT_EQ(read.frame_time, 0.02);
  EXPECT_LT(max_round_trip_error(skeleton, local, read), 1e-10 * skeleton_size(skeleton));
}

TEST(BvhRoundTrip, GimbalLockFramesComeBack) {
  AsfSkeleton asf = dof_rich_skeleton();
  asf.root.orientation = glm::dvec3(0.0);
  asf.bones[1].axis = glm::dvec3(0.0);  // spine: local rotation = Rz Ry Rx of its dofs
  const Skeleton skeleton(asf);
  AmcMotion motion = wavy_motion(asf, 40);
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    double* frame = motion.values.data() + f * motion.channels_per_frame;
    frame[4] = f % 2 == 0 ? 90.0 : -90.0;        // root ry: exactly locked
    frame[motion.channel_offset[1] + 1] = 90.0;  // spine ry
  }
  const std::vector<LocalPose> local = local_poses(skeleton, motion);
  const BvhMotion read = parse_bvh(write_bvh(skeleton, local, 0.01), "lock.bvh");
  EXPECT_LT(max_round_trip_error(skeleton, local, read), 1e-10 * skeleton_size(skeleton));
}

TEST(BvhRoundTrip, AReadFileWrittenAgainKeepsItsShape) {
  // BVH -> poses -> BVH: link bones of the reader come back as the same bones, nothing grows.
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const std::vector<LocalPose> local =
      local_poses(skeleton, make_synthetic_motion(asf, SynthKind::walk, 0.5, 60.0));
  const BvhMotion first = parse_bvh(write_bvh(skeleton, local, 1.0 / 60.0), "first.bvh");
  const Skeleton first_skeleton(first.skeleton);
  const std::vector<LocalPose> first_local = local_poses(first_skeleton, first.motion);
  const BvhMotion second =
      parse_bvh(write_bvh(first_skeleton, first_local, first.frame_time), "second.bvh");
  EXPECT_EQ(second.skeleton.bones.size(), first.skeleton.bones.size());
  EXPECT_LT(max_round_trip_error(first_skeleton, first_local, second),
            1e-10 * skeleton_size(first_skeleton));
}

}  // namespace
}  // namespace mocap::motion::test
