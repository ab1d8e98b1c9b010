// Foot contacts: thresholds relative to leg length, hysteresis, anchors, errors.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/foot_contacts.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion::test {
namespace {

// One foot moving along +Z at `speed` units/s except while its height is low.
std::array<FootTrack, 2> hand_tracks(const std::vector<double>& heights,
                                     const std::vector<double>& speeds, double fps) {
  std::array<FootTrack, 2> tracks;
  double z = 0.0;
  for (std::size_t f = 0; f < heights.size(); ++f) {
    z += speeds[f] / fps;
    tracks[0].ball.push_back({0.0, heights[f], z});
    tracks[0].toe.push_back({0.0, heights[f] + 0.5, z + 1.0});  // toe always higher: ball decides
    tracks[1].ball.push_back({5.0, 10.0, 0.0});                 // right foot in the air
    tracks[1].toe.push_back({5.0, 10.0, 1.0});
  }
  return tracks;
}

TEST(FootContacts, HysteresisKeepsANoisyPlantInOnePiece) {
  const double fps = 100.0;
  const double leg = 10.0;  // enter below 0.5 units, exit above 0.8 units (defaults)
  std::vector<double> heights, speeds;
  for (int f = 0; f < 100; ++f) {
    const bool plant = f >= 30 && f < 70;
    // Inside the plant the height wobbles across the enter threshold but stays below exit.
    heights.push_back(plant ? 0.45 + 0.15 * ((f % 2) ? 1.0 : -1.0) + 0.1 : 3.0);
    speeds.push_back(plant ? 0.0 : 40.0);
  }
  FootContactOptions options;
  options.use_ground_height = true;
  options.ground_height = 0.0;
  const FootContactResult result =
      detect_foot_contacts(hand_tracks(heights, speeds, fps), fps, leg, options);
  ASSERT_EQ(result.contacts.size(), 1u);
  EXPECT_EQ(result.contacts[0].foot, 0);
  // 30 has height 0.4 (< 0.5 enter): start; 31 is 0.7 (> enter but < exit): stays planted.
  // 69's central-difference speed already sees the move at 70, so the plant ends at 68.
  EXPECT_EQ(result.contacts[0].first_frame, 30u);
  EXPECT_EQ(result.contacts[0].last_frame, 68u);

  // Without hysteresis (exit = enter) the same plant falls apart into single frames.
  options.height_exit = options.height_enter;
  options.min_duration = 0.0;
  const FootContactResult chopped =
      detect_foot_contacts(hand_tracks(heights, speeds, fps), fps, leg, options);
  EXPECT_GT(chopped.contacts.size(), 10u);
}

TEST(FootContacts, ThresholdsScaleWithLegLength) {
  const double fps = 100.0;
  std::vector<double> heights(60, 1.0), speeds(60, 0.0);
  // Height 1.0: planted for a leg of 30 (enter below 1.5), not for a leg of 10 (below 0.5).
  FootContactOptions options;
  options.use_ground_height = true;
  EXPECT_EQ(
      detect_foot_contacts(hand_tracks(heights, speeds, fps), fps, 30.0, options).contacts.size(),
      1u);
  EXPECT_TRUE(
      detect_foot_contacts(hand_tracks(heights, speeds, fps), fps, 10.0, options).contacts.empty());
}

TEST(FootContacts, SyntheticWalkAlternatesFeetAndPlantsHoldStill) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 4.0);
  const auto legs = find_leg_bones(skeleton, cmu_leg_bone_names());
  const auto tracks = track_feet(skeleton, motion, legs);
  const double leg = mean_leg_length(skeleton, legs);
  EXPECT_NEAR(leg, 14.6, 1e-9);
  const FootContactResult result = detect_foot_contacts(tracks, 120.0, leg);
  std::array<int, 2> per_foot{0, 0};
  std::size_t planted_frames = 0;
  for (const FootContact& contact : result.contacts) {
    ++per_foot[static_cast<std::size_t>(contact.foot)];
    planted_frames += contact.frame_count();
    const FootTrack& track = tracks[static_cast<std::size_t>(contact.foot)];
    const auto& points = contact.anchor == ContactPoint::ball ? track.ball : track.toe;
    // A plant is where the foot stays: it slides far less than a stride (~9 units).
    EXPECT_LT(horizontal_slide(points, contact.first_frame, contact.last_frame), 0.1 * leg)
        << "foot " << contact.foot << " frames " << contact.first_frame << "-"
        << contact.last_frame;
  }
  const double strides = 4.0 / synth_stride_seconds(SynthKind::walk);
  EXPECT_GE(per_foot[0], static_cast<int>(strides) - 1);
  EXPECT_GE(per_foot[1], static_cast<int>(strides) - 1);
  // Walking keeps a foot down much of the time.
  EXPECT_GT(static_cast<double>(planted_frames), 0.4 * static_cast<double>(motion.frame_count));
}

TEST(FootContacts, SlideIsTheLargestHorizontalDistance) {
  const std::vector<glm::dvec3> points{{0, 0, 0}, {3, 100, 0}, {0, 0, 4}, {1, -5, 1}};
  EXPECT_DOUBLE_EQ(horizontal_slide(points, 0, 3), 5.0);  // (3,0) to (0,4); y ignored
  EXPECT_DOUBLE_EQ(horizontal_slide(points, 2, 2), 0.0);
}

TEST(FootContacts, BadInputIsRejectedWithItsName) {
  std::array<FootTrack, 2> tracks;
  FootContactOptions bad;
  bad.height_exit = 0.01;  // tighter than enter
  EXPECT_THROW(detect_foot_contacts(tracks, 120.0, 1.0, bad), std::invalid_argument);
  try {
    detect_foot_contacts(tracks, 120.0, 0.0);
    FAIL() << "zero leg length accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("degenerate legs"), std::string::npos) << e.what();
  }
  FootContactOptions nan_option;
  nan_option.speed_enter = NAN;
  EXPECT_THROW(detect_foot_contacts(tracks, 120.0, 1.0, nan_option), std::invalid_argument);
  tracks[0].ball.resize(3);
  EXPECT_THROW(detect_foot_contacts(tracks, 120.0, 1.0), std::invalid_argument);
}

TEST(FootContacts, MissingLegBonesAreListed) {
  AsfSkeleton asf = make_synthetic_skeleton();
  for (AsfBone& bone : asf.bones) {
    if (bone.name == "ltibia") bone.name = "lshin";
    if (bone.name == "rtoes") bone.name = "rtoe";
  }
  const Skeleton skeleton(asf);
  try {
    find_leg_bones(skeleton, cmu_leg_bone_names());
    FAIL() << "renamed leg bones accepted";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("ltibia"), std::string::npos) << message;
    EXPECT_NE(message.find("rtoes"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace mocap::motion::test
