// BVH files of our own making read into AsfSkeleton + AmcMotion (bvh.hpp's mapping), with world
// positions from the runtime Skeleton and the pose jobs checked against hand-computed values;
// the ASF/AMC writers on the result; the CMU file from ../shared/data.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "bvh_test_support.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/clip_sampler.hpp"

namespace mocap::motion::test {
namespace {

std::string crlf(std::string text) {
  std::string out;
  for (const char c : text) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

// Six channels on every joint in Z X Y order, tabs, a branching chest (link bones), 30 fps.
// Frame 1: the rest pose moved by (1, 2, 3). Frame 2: root Zrotation 90, chest Zrotation 90
// Xrotation 90 (the file order matters: Rz Rx differs from Rx Rz), the right arm moved up 2
// and turned Yrotation 90.
const std::string kSixChannels =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Chest\n"
    "\t{\n"
    "\t\tOFFSET 0 10 0\n"
    "\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\t\tJOINT Left Arm\n"
    "\t\t{\n"
    "\t\t\tOFFSET 5 0 0\n"
    "\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\t\t\tEnd Site\n"
    "\t\t\t{\n"
    "\t\t\t\tOFFSET 4 0 0\n"
    "\t\t\t}\n"
    "\t\t}\n"
    "\t\tJOINT Right Arm\n"
    "\t\t{\n"
    "\t\t\tOFFSET -5 0 0\n"
    "\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\t\t\tEnd Site\n"
    "\t\t\t{\n"
    "\t\t\t\tOFFSET -4 0 0\n"
    "\t\t\t}\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "1 2 3 0 0 0\t0 10 0 0 0 0\t5 0 0 0 0 0\t-5 0 0 0 0 0\n"
    "0 0 0 90 0 0\t0 10 0 90 90 0\t5 0 0 0 0 0\t-5 2 0 0 0 90\n";

TEST(BvhMapping, SixChannelsEveryJointBecomeBonesLinksAndDofs) {
  const BvhMotion bvh = parse_bvh(crlf(kSixChannels), "dir/six.bvh");
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.0333333);
  EXPECT_NEAR(bvh.fps(), 30.0, 1e-4);
  const AsfSkeleton& asf = bvh.skeleton;
  EXPECT_EQ(asf.name, "six");
  EXPECT_EQ(asf.units.angle, AngleUnit::degrees);
  EXPECT_EQ(asf.units.length, 1.0);
  // The root and the two-child chest have no length: their children hang from link bones.
  const std::vector<std::string> names = {
      "Hips", "Hips:Chest", "Chest", "Chest:Left Arm", "Left Arm", "Chest:Right Arm", "Right Arm"};
  ASSERT_EQ(asf.bones.size(), names.size());
  const std::vector<int> parents = {-1, 0, 1, 2, 3, 2, 5};
  for (std::size_t b = 0; b < names.size(); ++b) {
    EXPECT_EQ(asf.bones[b].name, names[b]);
    EXPECT_EQ(asf.bones[b].parent, parents[b]) << names[b];
    EXPECT_EQ(asf.bones[b].id, static_cast<int>(b));
  }
  EXPECT_EQ(asf.root.position, glm::dvec3(0.0));
  EXPECT_EQ(asf.bones[1].direction, glm::dvec3(0, 1, 0));
  EXPECT_EQ(asf.bones[1].length, 10.0);
  EXPECT_TRUE(asf.bones[1].dofs.empty());
  EXPECT_EQ(asf.bones[2].length, 0.0);
  EXPECT_EQ(asf.bones[2].direction, glm::dvec3(0.0));
  EXPECT_EQ(asf.bones[4].direction, glm::dvec3(1, 0, 0));  // to its End Site
  EXPECT_EQ(asf.bones[4].length, 4.0);
  EXPECT_EQ(asf.bones[6].direction, glm::dvec3(-1, 0, 0));

  // Root: channels in file order, rotations composed in axis_order = reversed (Y X Z).
  const std::vector<Dof> root_dofs = {Dof::tx, Dof::ty, Dof::tz, Dof::rz, Dof::rx, Dof::ry};
  EXPECT_EQ(asf.bones[0].dofs, root_dofs);
  EXPECT_EQ(asf.bones[0].axis_order, (AxisOrder{'Y', 'X', 'Z'}));
  // Other joints: positions, then the rotations in application order.
  const std::vector<Dof> joint_dofs = {Dof::tx, Dof::ty, Dof::tz, Dof::ry, Dof::rx, Dof::rz};
  EXPECT_EQ(asf.bones[2].dofs, joint_dofs);

  ASSERT_EQ(bvh.joints.size(), 4u);
  EXPECT_EQ(bvh.joints[2].name, "Left Arm");
  EXPECT_EQ(bvh.joints[2].parent, 1);
  EXPECT_EQ(bvh.joints[2].bone, 4);
  EXPECT_EQ(bvh.joints[2].end_site_bone, 4);
  EXPECT_EQ(bvh.joints[2].line, 10);
  EXPECT_EQ(bvh.joints[2].offset, glm::dvec3(5, 0, 0));
  EXPECT_EQ(*bvh.joints[2].end_site, glm::dvec3(4, 0, 0));
  EXPECT_FALSE(bvh.joints[1].end_site);
  EXPECT_EQ(bvh.joints[1].end_site_bone, -1);
  EXPECT_EQ(bvh.joints[3].channels.front(), BvhChannel::x_position);

  // The motion: skeleton channel order, exactly Skeleton's layout; positions minus OFFSET.
  const AmcMotion& motion = bvh.motion;
  const Skeleton skeleton(asf);
  EXPECT_EQ(motion.frame_count, 2u);
  EXPECT_EQ(motion.first_frame_label, 1);
  EXPECT_EQ(motion.angle, AngleUnit::degrees);
  EXPECT_EQ(motion.channels_per_frame, 24u);
  EXPECT_EQ(motion.channels_per_frame, skeleton.channel_count());
  EXPECT_EQ(motion.channel_offset, std::vector<std::size_t>(skeleton.channel_offsets().begin(),
                                                            skeleton.channel_offsets().end()));
  EXPECT_EQ(motion.file_bone_order, (std::vector<int>{0, 2, 4, 6}));
  ASSERT_EQ(motion.values.size(), 48u);
  const std::span<const double> second = motion.frame(1);
  // Hips 0 0 0 | rz 90 rx 0 ry 0
  EXPECT_EQ(std::vector<double>(second.begin(), second.begin() + 6),
            (std::vector<double>{0, 0, 0, 90, 0, 0}));
  // Chest: position 0 10 0 minus OFFSET 0 10 0; file Z X Y = 90 90 0 stored ry rx rz.
  EXPECT_EQ(std::vector<double>(second.begin() + 6, second.begin() + 12),
            (std::vector<double>{0, 0, 0, 0, 90, 90}));
  // Right Arm: -5 2 0 minus OFFSET -5 0 0; Y rotation 90 first in application order.
  EXPECT_EQ(std::vector<double>(second.begin() + 18, second.end()),
            (std::vector<double>{0, 2, 0, 90, 0, 0}));
}

TEST(BvhWorld, SixChannelsMatchHandComputedPositions) {
  const BvhMotion bvh = parse_bvh(crlf(kSixChannels));
  const Skeleton skeleton(bvh.skeleton);
  const auto origin = [&](const std::vector<WorldPose>& world, std::string_view joint) {
    return world[static_cast<std::size_t>(joint_named(bvh, joint).bone)].origin;
  };
  const auto end_site = [&](const std::vector<WorldPose>& world, std::string_view joint) {
    return world[static_cast<std::size_t>(joint_named(bvh, joint).end_site_bone)].tip;
  };

  const std::vector<WorldPose> rest = bvh_world(bvh, skeleton, 0);
  expect_point(origin(rest, "Hips"), {1, 2, 3}, "frame 0 Hips");
  expect_point(origin(rest, "Chest"), {1, 12, 3}, "frame 0 Chest");
  expect_point(origin(rest, "Left Arm"), {6, 12, 3}, "frame 0 Left Arm");
  expect_point(end_site(rest, "Left Arm"), {10, 12, 3}, "frame 0 Left Arm End Site");
  expect_point(origin(rest, "Right Arm"), {-4, 12, 3}, "frame 0 Right Arm");
  expect_point(end_site(rest, "Right Arm"), {-8, 12, 3}, "frame 0 Right Arm End Site");

  // Rz(90) takes x to y and y to -x; Rx(90) takes y to z and z to -y; Ry(90) takes x to -z.
  // The chest's world rotation is Rz90 (root) Rz90 Rx90 = Rz180 Rx90, origin Rz90 (0,10,0).
  // Left Arm: (5,0,0) -> Rx (5,0,0) -> Rz180 (-5,0,0); its End Site (4,0,0) -> (-4,0,0).
  // Right Arm: (-5,2,0) -> Rx (-5,0,2) -> Rz180 (5,0,2); its End Site under Rz180 Rx90 Ry90:
  // (-4,0,0) -> Ry (0,0,4) -> Rx (0,-4,0) -> Rz180 (0,4,0).
  const std::vector<WorldPose> turned = bvh_world(bvh, skeleton, 1);
  expect_point(origin(turned, "Hips"), {0, 0, 0}, "frame 1 Hips");
  expect_point(origin(turned, "Chest"), {-10, 0, 0}, "frame 1 Chest");
  expect_point(origin(turned, "Left Arm"), {-15, 0, 0}, "frame 1 Left Arm");
  expect_point(end_site(turned, "Left Arm"), {-19, 0, 0}, "frame 1 Left Arm End Site");
  expect_point(origin(turned, "Right Arm"), {-5, 0, 2}, "frame 1 Right Arm");
  expect_point(end_site(turned, "Right Arm"), {-5, 4, 2}, "frame 1 Right Arm End Site");
}

ClipSampleOutput world_output(std::span<WorldPose> world) {
  ClipSampleOutput out;
  out.world = world;
  return out;
}

// The same motion through ClipBuilder::from_motion and ClipSampler (what mocapd serves), at
// the frame times the file's Frame Time gives.
TEST(BvhWorld, ClipSamplerAgreesAtFrameTimes) {
  const BvhMotion bvh = parse_bvh(kSixChannels);
  ClipOrigin origin;
  origin.fps = bvh.fps();
  const Clip clip = ClipBuilder::from_motion("six", bvh.skeleton, bvh.motion, origin);
  ClipSampler sampler(clip, SampleMode::raw, SampleKind::world_tips, false);
  for (std::size_t f = 0; f < bvh.motion.frame_count; ++f) {
    std::vector<WorldPose> world(clip.skeleton.bone_count());
    sampler.sample(static_cast<double>(f) / bvh.fps(), world_output(world));
    const std::vector<WorldPose> expected = bvh_world(bvh, clip.skeleton, f);
    for (std::size_t b = 0; b < world.size(); ++b) {
      expect_point(world[b].origin, expected[b].origin, "origin of " + clip.asf.bones[b].name);
      expect_point(world[b].tip, expected[b].tip, "tip of " + clip.asf.bones[b].name);
    }
  }
  const std::vector<WorldPose> last = [&] {
    std::vector<WorldPose> world(clip.skeleton.bone_count());
    sampler.sample(1.0 / bvh.fps(), world_output(world));
    return world;
  }();
  expect_point(last[static_cast<std::size_t>(joint_named(bvh, "Right Arm").end_site_bone)].tip,
               {-5, 4, 2}, "sampled Right Arm End Site");
}

// One frame, zero offsets, three rotation channels only, names with spaces and punctuation,
// LF line ends, spaces for indentation, a joint with one child (a bone to it) and a
// zero-length End Site.
const std::string kOneFrame =
    "HIERARCHY\n"
    "ROOT   my root (v2)  \n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "  JOINT \tL.Hip/joint #1, 'x'\t\r\n"
    "  {\n"
    "    OFFSET 0 0 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    JOINT knee\n"
    "    {\n"
    "      OFFSET 0 -4 0\n"
    "      CHANNELS 3 Xrotation Yrotation Zrotation\n"
    "      End Site { OFFSET 0 0 0 }\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 1\n"
    "Frame Time: 0.0083333\n"
    "90 0 0 0 0 -90 0 0 0";

TEST(BvhMapping, OneFrameZeroOffsetsAndNamesWithSpacesAndPunctuation) {
  const BvhMotion bvh = parse_bvh(kOneFrame);
  ASSERT_EQ(bvh.joints.size(), 3u);
  EXPECT_EQ(bvh.joints[0].name, "my root (v2)");
  EXPECT_EQ(bvh.joints[1].name, "L.Hip/joint #1, 'x'");  // the rest of the line, trimmed
  EXPECT_EQ(bvh.joints[2].name, "knee");
  EXPECT_NEAR(bvh.fps(), 120.0, 1e-2);
  const AsfSkeleton& asf = bvh.skeleton;
  ASSERT_EQ(asf.bones.size(), 3u);  // a zero OFFSET needs no link bone
  EXPECT_EQ(asf.bones[0].name, "my root (v2)");
  EXPECT_EQ(asf.bones[0].axis_order, (AxisOrder{'X', 'Y', 'Z'}));
  EXPECT_EQ(asf.bones[1].parent, 0);
  EXPECT_EQ(asf.bones[1].direction, glm::dvec3(0, -1, 0));
  EXPECT_EQ(asf.bones[1].length, 4.0);
  EXPECT_EQ(asf.bones[2].length, 0.0);  // its End Site has a zero OFFSET
  EXPECT_EQ(asf.bones[2].direction, glm::dvec3(0.0));
  EXPECT_EQ(bvh.joints[2].end_site_bone, 2);
  EXPECT_EQ(asf.bones[2].dofs, (std::vector<Dof>{Dof::rz, Dof::ry, Dof::rx}));
  EXPECT_EQ(bvh.motion.frame_count, 1u);

  // Root Rz(90), hip Rx(-90): the hip stays at the origin (zero OFFSET); the knee's OFFSET
  // (0,-4,0) turns to (0,0,4) under Rx(-90), and Rz leaves z alone.
  const Skeleton skeleton(asf);
  const std::vector<WorldPose> world = bvh_world(bvh, skeleton, 0);
  expect_point(world[0].origin, {0, 0, 0}, "root");
  expect_point(world[1].origin, {0, 0, 0}, "hip");
  expect_point(world[2].origin, {0, 0, 4}, "knee");
  expect_point(world[2].tip, {0, 0, 4}, "knee End Site");
}

TEST(BvhMapping, RootAxisOrderIsItsRotationChannelsReversedThenTheMissingAxes) {
  const auto root_order = [](int count, const std::string& names) {
    std::string values;
    for (int k = 0; k < count; ++k) values += " 1";
    const BvhMotion bvh =
        parse_bvh("HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS " + std::to_string(count) + " " +
                  names + "\n}\nMOTION\nFrames: 1\nFrame Time: 1\n" + values + "\n");
    return std::string(bvh.skeleton.bones[0].axis_order.begin(),
                       bvh.skeleton.bones[0].axis_order.end());
  };
  EXPECT_EQ(root_order(3, "Zrotation Yrotation Xrotation"), "XYZ");
  EXPECT_EQ(root_order(3, "Yrotation Xrotation Zrotation"), "ZXY");
  EXPECT_EQ(root_order(2, "Xrotation Zrotation"), "ZXY");
  EXPECT_EQ(root_order(1, "Yrotation"), "YXZ");
  EXPECT_EQ(root_order(1, "Yposition"), "XYZ");
}

TEST(BvhMapping, PositionChannelsOfTheRootAreStoredRelativeToItsOffset) {
  // Root OFFSET (1, 2, 3) is the ASF root position; Yposition 7 is stored as 7 - 2.
  const BvhMotion bvh = parse_bvh(
      "HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 2 Yposition Zrotation\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.5\n7 30\n");
  EXPECT_EQ(bvh.skeleton.root.position, glm::dvec3(1, 2, 3));
  EXPECT_EQ(bvh.skeleton.bones[0].dofs, (std::vector<Dof>{Dof::ty, Dof::rz}));
  EXPECT_EQ(bvh.motion.values, (std::vector<double>{5, 30}));
  const Skeleton skeleton(bvh.skeleton);
  expect_point(bvh_world(bvh, skeleton, 0)[0].origin, {1, 7, 3}, "root");
  EXPECT_DOUBLE_EQ(bvh.fps(), 2.0);
}

TEST(BvhMapping, JointsWithoutChannelsAndEmptyFramesWhenNothingIsAnimated) {
  const BvhMotion bvh = parse_bvh(
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\nJOINT j\n{\nOFFSET 0 1 0\n}\n}\n"
      "MOTION\nFrames: 3\nFrame Time: 0.1\n");
  EXPECT_EQ(bvh.motion.frame_count, 3u);
  EXPECT_EQ(bvh.motion.channels_per_frame, 0u);
  EXPECT_TRUE(bvh.motion.file_bone_order.empty());
  ASSERT_EQ(bvh.skeleton.bones.size(), 3u);  // r, r:j, j
  EXPECT_EQ(bvh.skeleton.bones[1].name, "r:j");
  EXPECT_NO_THROW(Skeleton{bvh.skeleton});
}

// The ASF/AMC writers take the result once bone 0 is called "root" (write_asf requires it) and
// no name has a blank; zero-length bones (direction 0) and link bones read back identically.
TEST(BvhMapping, WritesAsAsfAndAmcThatReadBack) {
  std::string text = kSixChannels;
  for (const char* spaced : {"Left Arm", "Right Arm"}) {
    for (std::size_t at = text.find(spaced); at != std::string::npos; at = text.find(spaced))
      text[at + std::string_view(spaced).find(' ')] = '_';
  }
  BvhMotion bvh = parse_bvh(text, "six.bvh");
  bvh.skeleton.bones[0].name = "root";
  const AsfSkeleton asf = parse_asf(write_asf(bvh.skeleton));
  ASSERT_EQ(asf.bones.size(), bvh.skeleton.bones.size());
  for (std::size_t b = 0; b < asf.bones.size(); ++b) {
    EXPECT_EQ(asf.bones[b].name, bvh.skeleton.bones[b].name);
    EXPECT_EQ(asf.bones[b].direction, bvh.skeleton.bones[b].direction);
    EXPECT_EQ(asf.bones[b].length, bvh.skeleton.bones[b].length);
    EXPECT_EQ(asf.bones[b].dofs, bvh.skeleton.bones[b].dofs);
    EXPECT_EQ(asf.bones[b].parent, bvh.skeleton.bones[b].parent);
  }
  EXPECT_EQ(asf.bones[0].axis_order, bvh.skeleton.bones[0].axis_order);
  const AmcMotion amc = parse_amc(write_amc(bvh.motion, asf), asf);
  EXPECT_EQ(amc.values, bvh.motion.values);
  EXPECT_EQ(amc.frame_count, bvh.motion.frame_count);
}

TEST(BvhMapping, RecognisesBvhPathsInAnyCase) {
  EXPECT_TRUE(is_bvh_path("a/b/walk.bvh"));
  EXPECT_TRUE(is_bvh_path("WALK.BVH"));
  EXPECT_TRUE(is_bvh_path("walk.Bvh"));
  EXPECT_FALSE(is_bvh_path("walk.asf"));
  EXPECT_FALSE(is_bvh_path("bvh"));
  EXPECT_FALSE(is_bvh_path("walk.bvh.txt"));
}

// ---- the CMU conversion in ../shared/data ------------------------------------------------

TEST(BvhCmu, ReadsAllFramesAt120Fps) {
  if (!std::filesystem::is_regular_file(cmu_bvh_path()))
    GTEST_SKIP() << "shared test data not found: " << cmu_bvh_path()
                 << " is absent (set MOCAP_SHARED_DATA_DIR); skipping";
  const BvhMotion bvh = read_bvh_file(cmu_bvh_path());
  EXPECT_EQ(bvh.motion.frame_count, 994u);
  EXPECT_NEAR(bvh.fps(), 120.0, 1e-2);
  EXPECT_EQ(bvh.joints.size(), 31u);
  EXPECT_EQ(bvh.skeleton.name, "cmu_131_01");
  EXPECT_EQ(bvh.skeleton.bones[0].name, "Hips");
  EXPECT_EQ(bvh.skeleton.bones[0].axis_order, (AxisOrder{'X', 'Y', 'Z'}));
  // One bone per joint and no link bone: the conversion branches (at the root, Chest2 and
  // the wrists) only into children with a zero OFFSET.
  EXPECT_EQ(bvh.skeleton.bones.size(), 31u);
  EXPECT_EQ(bvh.skeleton.bones[static_cast<std::size_t>(joint_named(bvh, "Chest2").bone)].length,
            0.0);
  EXPECT_EQ(bvh.motion.channels_per_frame, 6u + 30u * 3u);
  const Skeleton skeleton(bvh.skeleton);
  EXPECT_EQ(skeleton.channel_count(), bvh.motion.channels_per_frame);
  for (std::size_t f = 0; f < bvh.motion.frame_count; f += 331) {
    const std::vector<WorldPose> world = bvh_world(bvh, skeleton, f);
    for (const WorldPose& pose : world) {
      EXPECT_TRUE(std::isfinite(pose.origin.x) && std::isfinite(pose.tip.y));
    }
  }
}

}  // namespace
}  // namespace mocap::motion::test
