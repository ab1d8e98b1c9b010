// The viewer's display-free parts: body sides and feet from a skeleton, the loop's source
// frame and cycle placement, trail sampling, HUD text, frame steps and the new options.

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "body_parts.hpp"
#include "hud_text.hpp"
#include "loop_source.hpp"
#include "motion_trails.hpp"
#include "playback.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {
namespace {

SkeletonBone bone(const std::string& name, int parent, glm::dvec3 direction, double length) {
  return {name, parent, direction, length};
}

// A CMU-like leg pair and spine (names as in CMU ASF files; +X is the subject's left).
SkeletonInfo cmu_like() {
  SkeletonInfo s;
  s.bones = {bone("root", -1, {0, 0, 0}, 0),       bone("lhipjoint", 0, {1, -1, 0}, 2),
             bone("lfemur", 1, {0, -1, 0}, 7),     bone("ltibia", 2, {0, -1, 0}, 7),
             bone("lfoot", 3, {0, 0, 1}, 2),       bone("ltoes", 4, {0, 0, 1}, 1),
             bone("rhipjoint", 0, {-1, -1, 0}, 2), bone("rfemur", 6, {0, -1, 0}, 7),
             bone("rtibia", 7, {0, -1, 0}, 7),     bone("rfoot", 8, {0, 0, 1}, 2),
             bone("rtoes", 9, {0, 0, 1}, 1),       bone("lowerback", 0, {0, 1, 0}, 3),
             bone("lowerneck", 11, {0, 1, 0}, 3),  bone("lclavicle", 12, {1, 0, 0}, 3),
             bone("head", 12, {0, 1, 0}, 2)};
  return s;
}

TEST(BodyParts, CmuNamesGiveSidesAndLowerbackStaysInTheMiddle) {
  const std::vector<BodySide> sides = body_sides(cmu_like());
  EXPECT_EQ(sides[0], BodySide::centre);   // root
  EXPECT_EQ(sides[1], BodySide::left);     // lhipjoint
  EXPECT_EQ(sides[3], BodySide::left);     // ltibia
  EXPECT_EQ(sides[8], BodySide::right);    // rtibia
  EXPECT_EQ(sides[11], BodySide::centre);  // lowerback: an l, but not a limb
  EXPECT_EQ(sides[12], BodySide::centre);  // lowerneck
  EXPECT_EQ(sides[13], BodySide::left);    // lclavicle
  EXPECT_EQ(sides[14], BodySide::centre);  // head
}

TEST(BodyParts, OtherSpellingsOfLeftAndRight) {
  for (const char* left :
       {"LeftUpLeg", "mixamorig:LeftFoot", "l_arm", "Arm.L", "thigh_l", "LHipJoint", "LThumb"}) {
    bool named = false;
    EXPECT_EQ(side_from_name(left, named), BodySide::left) << left;
    EXPECT_TRUE(named) << left;
  }
  for (const char* right : {"RightHand", "r_leg", "Leg.R", "RHipJoint"}) {
    bool named = false;
    EXPECT_EQ(side_from_name(right, named), BodySide::right) << right;
  }
  for (const char* neither : {"Hips", "Spine1", "LowerBack", "root", "Neck", "lowerback"}) {
    bool named = true;
    EXPECT_EQ(side_from_name(neither, named), BodySide::centre) << neither;
    EXPECT_FALSE(named) << neither;
  }
}

TEST(BodyParts, NamelessBonesTakeTheSideOfTheRestPose) {
  SkeletonInfo s;
  s.bones = {bone("b0", -1, {0, 0, 0}, 0),    bone("b1", 0, {1, -0.2, 0}, 2),
             bone("b2", 1, {-0.2, -1, 0}, 8),  // leans back over the mid-line: inherits left
             bone("b3", 0, {-1, -0.2, 0}, 2), bone("b4", 3, {0, -1, 0}, 8),
             bone("b5", 0, {0, 1, 0}, 6)};
  const std::vector<BodySide> sides = body_sides(s);
  EXPECT_EQ(sides[1], BodySide::left);
  EXPECT_EQ(sides[2], BodySide::left);
  EXPECT_EQ(sides[3], BodySide::right);
  EXPECT_EQ(sides[4], BodySide::right);
  EXPECT_EQ(sides[5], BodySide::centre);
}

TEST(BodyParts, FootPointsAreAnklesBallsAndToes) {
  EXPECT_EQ(foot_point_bones(cmu_like()), (std::vector<int>{3, 4, 5, 8, 9, 10}));
  // No foot names: the leaves low in the rest pose.
  SkeletonInfo s;
  s.bones = {bone("b0", -1, {0, 0, 0}, 0), bone("b1", 0, {0.3, -1, 0}, 9),
             bone("b2", 0, {-0.3, -1, 0}, 9), bone("b3", 0, {0, 1, 0}, 8)};
  EXPECT_EQ(foot_point_bones(s), (std::vector<int>{1, 2}));
}

TEST(LoopSource, ARecordedWindowSourcesEveryPhase) {
  // Frames 143..231 at 120 fps: an 88-frame cycle.
  const LoopSourceWindow window{143, 231, 0.0};
  EXPECT_NEAR(*loop_source_time(window, 120.0, 0.0), 143.0 / 120.0, 1e-12);
  EXPECT_NEAR(*loop_source_time(window, 120.0, 0.5), 143.0 / 120.0 + 0.5, 1e-12);
  EXPECT_EQ(loop_source_frame(window, 120.0, 0.5), 203);
  EXPECT_EQ(loop_source_frame(window, 120.0, 87.9 / 120.0), 231);
  EXPECT_FALSE(loop_source_time(window, 0.0, 0.5));
  EXPECT_FALSE(loop_source_time(LoopSourceWindow{}, 120.0, 0.5));
}

TEST(LoopSource, ASynthesisedTransitionHasNoSourceFrame) {
  // Frames 40..220 (1.5 s) as recorded, then a 1 s transition: a 2.5 s cycle.
  const LoopSourceWindow window{40, 220, 1.0};
  EXPECT_EQ(loop_source_frame(window, 120.0, 0.0), 40);
  EXPECT_EQ(loop_source_frame(window, 120.0, 1.5), 220);
  EXPECT_FALSE(loop_source_time(window, 120.0, 1.52));
  EXPECT_FALSE(loop_source_time(window, 120.0, 2.4));
}

TEST(LoopSource, PhaseAndCycleOfAnyTime) {
  EXPECT_EQ(loop_phase(2.5, 1.0).cycle, 2);
  EXPECT_NEAR(loop_phase(2.5, 1.0).phase_s, 0.5, 1e-12);
  EXPECT_EQ(loop_phase(-0.25, 1.0).cycle, -1);
  EXPECT_NEAR(loop_phase(-0.25, 1.0).phase_s, 0.75, 1e-12);
}

TEST(LoopSource, MovesTheSourcePoseRigidlyOntoItsCycle) {
  PoseFrame raw;
  raw.origins = {{1.0, 5.0, 2.0}};
  raw.tips = {{2.0, 3.0, 2.0}};
  raw.rotations = {glm::dquat(1.0, 0.0, 0.0, 0.0)};
  const glm::dvec3 loop_origin{1.0, 5.0, 2.0};
  const glm::dvec3 cycle_origin{11.0, 5.0, 32.0};
  const double yaw = std::numbers::pi / 4.0;  // per cycle: two cycles turn 90 degrees
  const PoseFrame moved = move_onto_cycle(raw, loop_origin, cycle_origin, 2, yaw);
  EXPECT_NEAR(glm::length(moved.origins[0] - cycle_origin), 0.0, 1e-12);
  // The tip was 1 unit along +X from the root; Ry(90 deg) takes +X to -Z.
  EXPECT_NEAR(glm::length(moved.tips[0] - glm::dvec3(11.0, 3.0, 31.0)), 0.0, 1e-12);
  const glm::dvec3 forward = moved.rotations[0] * glm::dvec3(0.0, 0.0, 1.0);
  EXPECT_NEAR(forward.x, 1.0, 1e-12);  // Ry(90 deg) takes +Z to +X
  const PoseFrame same = move_onto_cycle(raw, loop_origin, loop_origin, 0, yaw);
  EXPECT_NEAR(glm::length(same.tips[0] - raw.tips[0]), 0.0, 1e-12);
}

TEST(MotionTrails, AsksOnlyForTheGridTimesThatEnteredTheWindow) {
  TrailHistory trail(0.5, 10.0);
  std::vector<double> missing = trail.missing_times(1.0, 0.0);
  ASSERT_EQ(missing.size(), 6u);  // 0.5, 0.6, ... 1.0
  EXPECT_NEAR(missing.front(), 0.5, 1e-12);
  for (const double t : missing) trail.add(t, {{t, 0.0, 0.0}});
  missing = trail.missing_times(1.12, 0.0);
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_NEAR(missing[0], 1.1, 1e-12);
  trail.add(1.1, {{1.1, 0.0, 0.0}});
  const auto paths = trail.paths({{1.12, 0.0, 0.0}});
  ASSERT_EQ(paths.size(), 1u);
  ASSERT_EQ(paths[0].size(), 6u);  // 0.7 .. 1.1 kept (0.5 and 0.6 left the window), then now
  EXPECT_NEAR(paths[0].front().x, 0.7, 1e-6);
  EXPECT_NEAR(paths[0].back().x, 1.12, 1e-6);
  // Raw and fit clips have no time before 0.
  TrailHistory early(1.0, 10.0);
  EXPECT_EQ(early.missing_times(0.25, 0.0).size(), 3u);  // 0, 0.1, 0.2
  const std::vector<double> looped =
      early.missing_times(0.25, -std::numeric_limits<double>::infinity());
  ASSERT_EQ(looped.size(), 10u);  // -0.7 .. 0.2
  EXPECT_NEAR(looped.front(), -0.7, 1e-12);
  TrailHistory off(0.0, 10.0);
  EXPECT_TRUE(off.missing_times(1.0, 0.0).empty());
}

TEST(HudText, SaysClipModeTimeFrameAndCycle) {
  HudInfo info;
  info.clip = "run";
  info.mode = SampleMode::fit;
  info.time_s = 0.5;
  info.fps = 120.0;
  info.frame_count = 141;
  std::vector<std::string> lines = hud_lines(info);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0], "clip run   mode fit");
  EXPECT_EQ(lines[1], "t 0.500 s   frame 60 / 141");
  info.mode = SampleMode::loop;
  info.time_s = 2.0;
  info.cycle = 2;
  info.phase_s = 0.517;
  info.source_frame = 85;
  info.compare = "run60 (loop, beside)";
  lines = hud_lines(info);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[1], "t 2.000 s   cycle 2   phase 0.517 s");
  EXPECT_EQ(lines[2], "source frame 85 / 141");
  EXPECT_EQ(lines[3], "compare run60 (loop, beside)");
  info.source_frame.reset();
  info.in_transition = true;
  lines = hud_lines(info);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[2], "synthesised transition: no source frame");
  EXPECT_EQ(frame_at(10.0, 120.0, 141), 140);  // clamped to the last frame
  EXPECT_EQ(frame_at(1.0 / 120.0 * 3.0, 120.0, 141), 3);
}

// The timeline's label: the frame, or in loop mode the cycle and its source frame; a phase in
// the synthesised transition says so instead of naming a frame.
TEST(HudText, TimelineNamesTheSourceFrameOrTheTransition) {
  HudInfo info;
  info.mode = SampleMode::fit;
  info.time_s = 0.5;
  info.fps = 120.0;
  info.frame_count = 141;
  EXPECT_EQ(timeline_format(info), "%.3f s  frame 60 / 141");
  info.mode = SampleMode::loop;
  info.cycle = 3;
  info.source_frame = 85;
  EXPECT_EQ(timeline_format(info), "cycle 3  %.3f s  source frame 85");
  info.source_frame.reset();
  info.in_transition = true;
  EXPECT_EQ(timeline_format(info), "cycle 3  %.3f s  synthesised transition");
}

TEST(Playback, StepsWholeFramesAndPauses) {
  Playback playback;
  playback.set_clip({"walk", 3.0, false, 0.0, 120.0, 360}, SampleMode::fit);
  playback.seek(0.5004);  // nearest frame 60
  playback.step_frames(2, 120.0);
  EXPECT_FALSE(playback.playing);
  EXPECT_NEAR(playback.time(), 62.0 / 120.0, 1e-12);
  playback.step_frames(-63, 120.0);  // before 0: wraps to the end like playing backwards
  EXPECT_NEAR(playback.time(), 3.0 - 1.0 / 120.0, 1e-9);
}

TEST(ViewerOptions, CompareLayoutAndFloor) {
  EXPECT_EQ(parse_compare_layout("side"), CompareLayout::side);
  EXPECT_EQ(parse_compare_layout("overlay"), CompareLayout::overlay);
  EXPECT_EQ(parse_compare_layout("beside"), std::nullopt);
  EXPECT_DOUBLE_EQ(parse_floor_height("-1.5"), -1.5);
  for (const char* bad : {"", "x", "1.5m", "nan", "inf"})
    EXPECT_THROW(parse_floor_height(bad), std::invalid_argument) << bad;
}

}  // namespace
}  // namespace mocap::viewer
