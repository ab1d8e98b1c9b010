// The floor figures of a retarget (foot_ground.hpp) on hand-made tracks, and the floor
// constraint of the retarget on the synthetic walk (fast: runs under the sanitizers too).

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "mocap/motion/foot_ground.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion::test {
namespace {

// Both feet, every point at (x, y, 0) per frame, the points of a foot 1 unit apart in x.
FootPointTracks flat_tracks(const std::vector<double>& x, const std::vector<double>& y) {
  FootPointTracks tracks;
  for (auto& foot : tracks)
    for (std::size_t p = 0; p < 3; ++p)
      for (std::size_t f = 0; f < x.size(); ++f)
        foot[p].push_back({x[f] + static_cast<double>(p), y[f], 0.0});
  return tracks;
}

TEST(FootGround, MeasuresPenetrationClearanceSlideAndDeviation) {
  // Source: planted (frames 0-2, y = 0, still), then a swing up to 5 units.
  const FootPointTracks source = flat_tracks({0, 0, 0, 1, 2, 3}, {0, 0, 0, 2, 5, 2});
  // Target: sinks 0.5 below the floor at frame 1 and slides 0.3 there; swings only to 1.
  const FootPointTracks target = flat_tracks({0, 0.3, 0, 1, 2, 3}, {0, -0.5, 0, 1, 1, 1});
  FootContactResult contacts;
  contacts.contacts.push_back({0, 0, 2, ContactPoint::ball});
  GroundMeasureOptions options;
  options.clearance_band = 0.4;  // x leg length 10: asked up to 4 units
  const GroundMeasure g = measure_ground(source, target, contacts, 10.0, options);
  EXPECT_DOUBLE_EQ(g.floor, 0.0);
  EXPECT_DOUBLE_EQ(g.penetration, 0.5);
  EXPECT_EQ(g.points[0][2].penetration_frame, 1u);
  // Frame 4: asked min(5, 4) = 4, has 1. The right foot has no contact: frames 0-2 count as
  // swing there too, and ask nothing more than they have (0).
  EXPECT_DOUBLE_EQ(g.points[0][1].clearance_deficit, 3.0);
  EXPECT_EQ(g.points[0][1].clearance_frame, 4u);
  EXPECT_DOUBLE_EQ(g.points[0][0].plant_slide, 0.3);
  EXPECT_DOUBLE_EQ(g.points[0][0].source_plant_slide, 0.0);
  EXPECT_DOUBLE_EQ(g.points[1][0].plant_slide, 0.0);  // no contact of that foot
  EXPECT_DOUBLE_EQ(g.deviation, 4.0);                 // frame 4: 5 -> 1
  ASSERT_EQ(g.contacts.size(), 1u);
  EXPECT_DOUBLE_EQ(g.contacts[0].penetration[2], 0.5);
  EXPECT_EQ(g.contacts[0].swing_first, 3u);
  EXPECT_EQ(g.contacts[0].swing_last, 5u);
  EXPECT_DOUBLE_EQ(g.contacts[0].swing_clearance_deficit, 3.0);
  // The target unchanged measures nothing.
  const GroundMeasure same = measure_ground(source, source, contacts, 10.0, options);
  EXPECT_DOUBLE_EQ(same.penetration, 0.0);
  EXPECT_DOUBLE_EQ(same.clearance_deficit, 0.0);
  EXPECT_DOUBLE_EQ(same.deviation, 0.0);
  const FootPointTracks shorter = flat_tracks({0, 0}, {0, 0});
  EXPECT_THROW(measure_ground(source, shorter, contacts, 10.0), std::invalid_argument);
}

TEST(FootGround, SwingFeetOfTheSyntheticWalkStayAboveTheFloor) {
  // 10 % legs: the naive swing drags the full-size feet through the floor; the floor
  // constraint pitches and raises them (within the step the source makes at most).
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 3.0);
  const AsfSkeleton dst = scale_leg_lengths(asf, 0.1, 0.1);
  const RetargetResult before = retarget(asf, motion, dst);
  RetargetOptions with_floor;
  with_floor.floor_constraint = true;
  const RetargetResult after = retarget(asf, motion, dst, with_floor);
  const auto swing_penetration = [](const RetargetResult& r) {
    double worst = 0.0;
    for (const ContactGround& c : r.ground.contacts)
      worst = std::max(worst, c.swing_clearance_deficit);
    return worst;
  };
  std::printf("swing clearance shortfall %.4f -> %.4f, penetration %.4f -> %.4f units\n",
              swing_penetration(before), swing_penetration(after), before.ground.penetration,
              after.ground.penetration);
  EXPECT_GT(swing_penetration(before), 0.05) << "the naive swing clears the floor: moot";
  EXPECT_LT(swing_penetration(after), 0.5 * swing_penetration(before));
  EXPECT_GT(after.lifted_frames, 0u);
  EXPECT_LE(after.result_max_step, after.source_max_step * (1.0 + 1e-9));
  for (const ContactReport& report : after.reports)
    EXPECT_LT(report.slide_after, 1e-6) << "the lift touched a planted frame";
}

}  // namespace
}  // namespace mocap::motion::test
