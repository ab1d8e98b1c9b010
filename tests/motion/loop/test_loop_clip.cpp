// LoopClip: C0/C1/C2 across the seam, root motion that accumulates cycle after cycle.

#include <array>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_support.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

// At 125 fps the synthetic run's 0.72 s stride is exactly 90 frames, so a one-stride window
// is a perfect cycle with no net yaw: a straight run.
constexpr double kFps = 125.0;
constexpr std::size_t kRunStart = 10;
const std::size_t kRunFrames =
    static_cast<std::size_t>(std::lround(synth_stride_seconds(SynthKind::run) * kFps));

struct Fixture {
  LoadedClip loaded;
  Skeleton skeleton;
  RawClip raw;
  explicit Fixture(LoadedClip clip, double fps = RawClip::kDefaultFps)
      : loaded(std::move(clip)), skeleton(loaded.asf), raw(skeleton, loaded.motion, fps) {}
};

LoadedClip synthetic_run_at(double fps) {
  LoadedClip loaded;
  loaded.asf = make_synthetic_skeleton();
  loaded.motion = make_synthetic_motion(loaded.asf, SynthKind::run, 3.0, fps);
  return loaded;
}

Fixture synthetic_run() { return Fixture(synthetic_run_at(kFps), kFps); }

// The run turning at a constant yaw rate (degrees per second): heading and path.
Fixture turning_run(double degrees_per_second) {
  LoadedClip loaded = synthetic_run_at(kFps);
  add_constant_turn(loaded.motion, degrees_per_second, kFps);
  return Fixture(std::move(loaded), kFps);
}

std::vector<glm::dvec3> loop_joints(const LoopClip& loop, double time) {
  std::vector<LocalPose> local(loop.bone_count());
  std::vector<WorldPose> world(loop.bone_count());
  EXPECT_TRUE((LoopSampleJob{&loop, time, local}.Run()));
  EXPECT_TRUE((LocalToWorldJob{&loop.skeleton(), local, world}.Run()));
  std::vector<glm::dvec3> joints{world[0].origin};
  for (const WorldPose& pose : world) joints.push_back(pose.tip);
  return joints;
}

TEST(LoopClip, EveryCurveIsC2AcrossTheSeam) {
  const Fixture run = synthetic_run();
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const double period = loop.period();
  constexpr double kEpsilon = 1e-9;
  ASSERT_EQ(loop.curves().size(), LoopClip::kRootCurves + run.skeleton.channel_count() - 6);
  for (std::size_t i = 0; i < loop.curves().size(); ++i) {
    const PeriodicCubicBSpline& curve = loop.curves()[i];
    for (const int k : {1, 2, 7}) {
      const SplineSample before = curve.evaluate(k * period - kEpsilon);
      const SplineSample after = curve.evaluate(k * period + kEpsilon);
      const SplineSample start = curve.evaluate(kEpsilon);
      EXPECT_NEAR(before.value, after.value, 1e-6) << "curve " << i << " seam " << k;
      EXPECT_NEAR(before.first, after.first, 1e-4 * (1 + std::abs(after.first))) << i;
      EXPECT_NEAR(before.second, after.second, 1e-3 * (1 + std::abs(after.second))) << i;
      // Every cycle repeats the first (drift is carried outside the curves).
      EXPECT_NEAR(after.value, start.value, 1e-9 * (1 + std::abs(start.value))) << i;
      EXPECT_NEAR(after.first, start.first, 1e-6 * (1 + std::abs(start.first))) << i;
      EXPECT_NEAR(after.second, start.second, 1e-5 * (1 + std::abs(start.second))) << i;
    }
  }
}

// One-sided first and second differences of the root path meet at the seam as well as they
// do inside a cycle: C1 and C2 of the accumulated world motion, not just of the curves.
void expect_root_path_c2(const LoopClip& loop) {
  // Second-order one-sided stencils with h well inside one knot span: left and right
  // estimates agree to O(h^2); a kink or a curvature step would show up at full size.
  const double h = 1e-5;
  auto mismatch = [&](double s) {
    auto p = [&](double t) {
      const LoopRootMotion m = loop.root_motion(t);
      return glm::dvec4(m.position, m.heading);
    };
    const glm::dvec4 left1 = (3.0 * p(s) - 4.0 * p(s - h) + p(s - 2 * h)) / (2 * h);
    const glm::dvec4 right1 = (-3.0 * p(s) + 4.0 * p(s + h) - p(s + 2 * h)) / (2 * h);
    const glm::dvec4 left2 =
        (2.0 * p(s) - 5.0 * p(s - h) + 4.0 * p(s - 2 * h) - p(s - 3 * h)) / (h * h);
    const glm::dvec4 right2 =
        (2.0 * p(s) - 5.0 * p(s + h) + 4.0 * p(s + 2 * h) - p(s + 3 * h)) / (h * h);
    return std::array<double, 3>{glm::distance(p(s - 1e-9), p(s + 1e-9)),
                                 glm::distance(left1, right1), glm::distance(left2, right2)};
  };
  for (const int k : {1, 4, 9}) {
    const auto seam = mismatch(k * loop.period());
    const auto inside = mismatch((k + 0.37) * loop.period());
    EXPECT_LT(seam[0], 1e-6) << "C0 at seam " << k;
    EXPECT_LT(seam[1], 10.0 * inside[1] + 1e-3) << "C1 at seam " << k;  // units/s
    EXPECT_LT(seam[2], 10.0 * inside[2] + 1.0) << "C2 at seam " << k;   // units/s^2
  }
}

TEST(LoopClip, StraightRunAccumulatesStride) {
  const Fixture run = synthetic_run();
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const LoopReport& report = loop.report();
  EXPECT_EQ(report.start_frame, kRunStart);
  EXPECT_EQ(report.end_frame, kRunStart + kRunFrames);
  EXPECT_NEAR(report.period_s, static_cast<double>(kRunFrames) / kFps, 1e-12);
  EXPECT_LT(std::abs(report.yaw_per_cycle_deg), 0.5);
  // The synthetic run travels along +Z.
  EXPECT_GT(report.stride.z, 5.0);
  EXPECT_LT(std::abs(report.stride.x), 0.05 * report.stride.z);
  EXPECT_NEAR(report.stride.y, 0.0, 1e-9);
  const glm::dvec3 start = loop.root_motion(0.0).position;
  const glm::dvec3 raw_step = run.raw.frame_pose(kRunStart + kRunFrames)[0].translation -
                              run.raw.frame_pose(kRunStart)[0].translation;
  EXPECT_NEAR(report.stride.z, raw_step.z, 1e-6);
  for (int k = 1; k <= 10; ++k) {
    const glm::dvec3 at = loop.root_motion(k * loop.period()).position;
    EXPECT_LT(glm::distance(at - start, static_cast<double>(k) * report.stride),
              1e-3 * k * glm::length(report.stride))
        << "after " << k << " cycles";
  }
  expect_root_path_c2(loop);
}

TEST(LoopClip, TurningCycleWalksACircle) {
  const Fixture run = turning_run(20.0);  // 14.4 degrees per 0.72 s cycle
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const LoopReport& report = loop.report();
  EXPECT_TRUE(report.turning);
  EXPECT_NEAR(report.yaw_per_cycle_deg, 20.0 * report.period_s, 0.5);
  const double yaw = report.yaw_per_cycle_deg * std::numbers::pi / 180.0;
  // Independent accumulation: each cycle's stride is the first one turned by k * yaw.
  glm::dvec3 expected = loop.root_motion(0.0).position;
  for (int k = 1; k <= 25; ++k) {
    const double turn = (k - 1) * yaw;
    const glm::dvec3 s = report.stride;
    expected += glm::dvec3(s.x * std::cos(turn) + s.z * std::sin(turn), 0.0,
                           -s.x * std::sin(turn) + s.z * std::cos(turn));
    const glm::dvec3 at = loop.root_motion(k * loop.period()).position;
    EXPECT_LT(glm::distance(glm::dvec3(at.x, 0, at.z), glm::dvec3(expected.x, 0, expected.z)),
              1e-6 * k)
        << "cycle " << k;
    EXPECT_NEAR(loop.root_motion(k * loop.period()).heading - loop.root_motion(0.0).heading,
                k * yaw, 1e-9);
  }
  expect_root_path_c2(loop);
}

// The synthetic run with root RY ramped at `degrees_per_second` and, unless `travel`, the
// horizontal translation held at frame 0's.
Fixture run_with_heading_ramp(double degrees_per_second, bool travel) {
  LoadedClip loaded = synthetic_run_at(kFps);
  AmcMotion& motion = loaded.motion;
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    double* frame = &motion.values[f * motion.channels_per_frame];
    frame[4] += degrees_per_second * static_cast<double>(f) / kFps;  // TX TY TZ RX RY RZ
    if (!travel) {
      frame[0] = motion.values[0];
      frame[2] = motion.values[2];
    }
  }
  return Fixture(std::move(loaded), kFps);
}

// The pelvis turning while the path goes straight (09_06 drifts by ~5 degrees per cycle this
// way): the loop follows the path and keeps running along its stride.
TEST(LoopClip, HeadingDriftOnAStraightPathKeepsRunningStraight) {
  const Fixture run = run_with_heading_ramp(20.0, true);
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const LoopReport& report = loop.report();
  EXPECT_NEAR(report.seam_heading_yaw_deg, 20.0 * report.period_s, 0.5);
  EXPECT_NEAR(report.path_yaw_weight, 1.0, 1e-12);
  EXPECT_LT(std::abs(report.yaw_per_cycle_deg), 0.1);
  const glm::dvec3 start = loop.root_motion(0.0).position;
  const double stride = std::hypot(report.stride.x, report.stride.z);
  for (const int k : {10, 100}) {
    const glm::dvec3 at = loop.root_motion(k * loop.period()).position - start;
    EXPECT_NEAR(std::hypot(at.x, at.z) / (k * stride), 1.0, 1e-3) << "after " << k << " cycles";
  }
}

// Turning on the spot: no path to follow, so the loop turns with the heading.
TEST(LoopClip, TurningInPlaceFollowsTheHeading) {
  const Fixture run = run_with_heading_ramp(20.0, false);
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const LoopReport& report = loop.report();
  EXPECT_NEAR(report.path_yaw_weight, 0.0, 1e-12);
  EXPECT_NEAR(report.yaw_per_cycle_deg, 20.0 * report.period_s, 0.5);
  EXPECT_NEAR(loop.root_motion(40 * loop.period()).heading - loop.root_motion(0.0).heading,
              40 * report.yaw_per_cycle_deg * std::numbers::pi / 180.0, 1e-9);
}

TEST(LoopClip, PoseAtEachCycleStartIsTheFirstPoseMovedAndTurned) {
  const Fixture run = turning_run(20.0);
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const std::vector<glm::dvec3> first = loop_joints(loop, 0.0);
  const LoopRootMotion root0 = loop.root_motion(0.0);
  for (const int k : {1, 5}) {
    const double t = k * loop.period();
    const std::vector<glm::dvec3> later = loop_joints(loop, t);
    const LoopRootMotion rootk = loop.root_motion(t);
    const double turn = rootk.heading - root0.heading;
    for (std::size_t j = 0; j < first.size(); ++j) {
      const glm::dvec3 r = first[j] - root0.position;
      const glm::dvec3 turned(r.x * std::cos(turn) + r.z * std::sin(turn), r.y,
                              -r.x * std::sin(turn) + r.z * std::cos(turn));
      EXPECT_LT(glm::distance(later[j], rootk.position + turned), 1e-6) << j;
    }
  }
}

TEST(LoopClip, FirstCycleFollowsTheRawWindow) {
  const Fixture run = synthetic_run();
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  std::vector<LocalPose> local(run.skeleton.bone_count());
  std::vector<WorldPose> raw_world(run.skeleton.bone_count());
  std::vector<WorldPose> loop_world(run.skeleton.bone_count());
  double worst = 0.0;
  for (std::size_t i = 0; i <= kRunFrames; ++i) {
    ASSERT_TRUE((LoopSampleJob{&loop, static_cast<double>(i) / kFps, local}.Run()));
    ASSERT_TRUE((LocalToWorldJob{&run.skeleton, local, loop_world}.Run()));
    ASSERT_TRUE(
        (LocalToWorldJob{&run.skeleton, run.raw.frame_pose(kRunStart + i), raw_world}.Run()));
    worst = std::max(worst, max_joint_distance(loop_world, raw_world));
  }
  // A perfect cycle, but the gait's contact kinks make the one-sided end slopes used by the
  // seam spreading disagree a little, and that ramp is spread over the cycle.
  EXPECT_LT(worst, 0.5);
  EXPECT_GT(worst, 0.0);
}

TEST(LoopClip, SeamJumpsAreLikeOrdinaryFrames) {
  const Fixture run = synthetic_run();
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  const LoopReport& report = loop.report();
  EXPECT_GT(report.position.raw_median, 0.0);
  EXPECT_LT(report.position.loop, 3.0 * report.position.raw_median);
  EXPECT_LT(report.velocity.loop, 3.0 * report.velocity.raw_median);
  EXPECT_LT(report.acceleration.loop, 3.0 * report.acceleration.raw_median);
  EXPECT_GT(report.control_points, 0u);
}

TEST(LoopClip, RunWindowOnRealData) {
  MOCAP_REQUIRE_SHARED_DATA();
  const Fixture run(load_shared_clip("cmu_09/09-run.asf", "cmu_09/09_06-run.amc"));
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, LoopSettings{});
  const LoopReport& report = loop.report();
  EXPECT_GE(report.period_s, LoopSearchOptions{}.min_cycle_seconds);
  // Keeps running forward: each cycle start is farther from the first (while the net turn
  // over the 10 cycles stays under half a turn).
  ASSERT_LT(std::abs(report.yaw_per_cycle_deg) * 10.0, 180.0);
  const glm::dvec3 start = loop.root_motion(0.0).position;
  double previous = 0.0;
  for (int k = 1; k <= 10; ++k) {
    const glm::dvec3 at = loop.root_motion(k * loop.period()).position;
    const double distance = glm::length(glm::dvec3(at.x - start.x, 0.0, at.z - start.z));
    EXPECT_GT(distance, previous + 1e-3) << k;
    previous = distance;
  }
  expect_root_path_c2(loop);
  EXPECT_LT(report.acceleration.loop, report.acceleration.naive_cut + 1e-9);
  // The path, not the pelvis, sets the turn: the heading at A and B differs by several degrees
  // (8.8 on the automatic window) while the recorded path bends by about 1 degree per cycle.
  // After 50 cycles (37 s, 130 m) the run is still within a few degrees of a straight line.
  EXPECT_NEAR(report.path_yaw_weight, 1.0, 1e-12);
  EXPECT_GT(std::abs(report.seam_heading_yaw_deg), 4.0);
  EXPECT_LT(std::abs(report.yaw_per_cycle_deg), 1.5);
  const glm::dvec3 far = loop.root_motion(50 * loop.period()).position - start;
  const double stride = std::hypot(report.stride.x, report.stride.z);
  EXPECT_GT(std::hypot(far.x, far.z) / (50 * stride), 0.9);
}

TEST(LoopSampleJob, RejectsBadJobs) {
  const Fixture run = synthetic_run();
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, kRunStart, kRunStart + kRunFrames);
  std::vector<LocalPose> local(loop.bone_count());
  EXPECT_TRUE((LoopSampleJob{&loop, 1234.5, local}.Run()));
  EXPECT_FALSE((LoopSampleJob{nullptr, 0.0, local}.Run()));
  EXPECT_FALSE((LoopSampleJob{&loop, std::nan(""), local}.Run()));
  std::vector<LocalPose> short_output(loop.bone_count() - 1);
  EXPECT_FALSE((LoopSampleJob{&loop, 0.0, short_output}.Run()));
}

}  // namespace
}  // namespace mocap::motion::test
