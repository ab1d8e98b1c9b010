// Multilevel loops: periodic per level, seam absorbed by the coarse levels, and the comparison
// with the single-level LoopClip.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/multilevel_loop.hpp"
#include "mocap/motion/synth.hpp"
#include "multilevel_test_support.hpp"
#include "shared_data.hpp"

namespace mocap::motion {
namespace {

using mocap::test::expect_invalid_argument;

struct Clip {
  AsfSkeleton asf;
  Skeleton skeleton;
  AmcMotion amc;
  RawClip raw;
  Clip(AsfSkeleton a, AmcMotion m)
      : asf(std::move(a)), skeleton(asf), amc(std::move(m)), raw(skeleton, amc) {}
};

LoopPoseFn multilevel_pose(const MultilevelLoop& loop) {
  return [&loop](double t, std::span<LocalPose> out) {
    MultilevelLoopSampleJob{&loop, t, {}, out}.Run();
  };
}

TEST(MultilevelLoop, SyntheticRunLoopsSeamlessly) {
  AsfSkeleton asf = make_synthetic_skeleton();
  AmcMotion amc = make_synthetic_motion(asf, SynthKind::run, 3.0);
  const Clip clip(std::move(asf), std::move(amc));
  // A fixed window (the search's choice may change): two strides, which do not quite close.
  const LoopWindow window{14, 187, 0.0};
  const MultilevelLoop loop = build_multilevel_loop(clip.skeleton, clip.raw, window);
  EXPECT_NEAR(loop.period(), static_cast<double>(window.end_frame - window.start_frame) / 120.0,
              1e-12);
  for (std::size_t c = 0; c < loop.channel_count(); ++c) {
    // Root translations first, then angles. Levels stop short of interpolation, so the kinks
    // of the synthetic gait (foot strikes, the flight phase) can stay a little above.
    const double tol = c < 3 ? 0.002 : 0.05;
    EXPECT_LE(loop.channel_errors()[c], 15 * tol) << c;
  }
  const LoopQuality q =
      measure_loop_quality(clip.skeleton, clip.raw, window.start_frame, window.end_frame,
                           loop.period(), multilevel_pose(loop));
  // The seam is no worse than an ordinary frame step of the clip itself.
  EXPECT_LT(q.seam_position, 1.2 * q.raw_position);
  EXPECT_LT(q.seam_velocity, 2.0 * q.raw_velocity + 1e-6);
  // Fidelity on a par with the single-level loop on the same window.
  const LoopClip single = build_loop_clip(clip.skeleton, clip.raw, window);
  const LoopQuality qs =
      measure_loop_quality(clip.skeleton, clip.raw, window.start_frame, window.end_frame,
                           single.period(), [&](double t, std::span<LocalPose> out) {
                             LoopSampleJob{&single, t, out}.Run();
                           });
  std::cout << "[ synthetic run ] fidelity max: multilevel " << q.max_error << ", single "
            << qs.max_error << "; seam position " << q.seam_position << " vs raw step "
            << q.raw_position << "\n";
  EXPECT_LT(q.max_error, 2.0 * qs.max_error + 0.05);
  // Root travels: one period on, the root has moved by the window's stride.
  std::vector<LocalPose> p0(loop.bone_count()), p1(loop.bone_count());
  ASSERT_TRUE((MultilevelLoopSampleJob{&loop, 0.2, {}, p0}.Run()));
  ASSERT_TRUE((MultilevelLoopSampleJob{&loop, 0.2 + 2 * loop.period(), {}, p1}.Run()));
  const double travel =
      clip.raw.frame_channels(window.end_frame)[2] - clip.raw.frame_channels(window.start_frame)[2];
  EXPECT_GT(std::abs(travel), 1.0);
  EXPECT_NEAR(p1[0].translation.z - p0[0].translation.z, 2 * travel, 1e-6);
  EXPECT_NEAR(p1[0].translation.y, p0[0].translation.y, 1e-9);
}

TEST(MultilevelLoop, CoarseLevelsAbsorbTheSeamMismatch) {
  AsfSkeleton asf = make_synthetic_skeleton();
  AmcMotion amc = make_synthetic_motion(asf, SynthKind::walk, 3.0);
  const Skeleton skeleton(asf);
  const int femur = asf.find_bone("lfemur");
  const std::size_t channel = amc.channel_offset[static_cast<std::size_t>(femur)];
  const auto stride =
      static_cast<std::size_t>(std::round(synth_stride_seconds(SynthKind::walk) * 120));
  const LoopWindow window{0, stride, 0.0};
  // Same motion, plus a slow 8-degree ramp over the window: the cycle no longer closes.
  AmcMotion skewed = amc;
  for (std::size_t f = 0; f <= stride; ++f)
    skewed.values[f * amc.channels_per_frame + channel] +=
        8.0 * static_cast<double>(f) / static_cast<double>(stride);
  const MultilevelLoopSettings fine_settings{.angle_tolerance = 1e-4};
  const MultilevelLoop clean =
      build_multilevel_loop(skeleton, RawClip(skeleton, amc), window, fine_settings);
  const MultilevelLoop bent =
      build_multilevel_loop(skeleton, RawClip(skeleton, skewed), window, fine_settings);
  const MultilevelPeriodicSpline& a = clean.channels()[channel];
  const MultilevelPeriodicSpline& b = bent.channels()[channel];
  ASSERT_GE(std::min(a.level_count(), b.level_count()), 4u);
  double coarse = 0.0, fine = 0.0, fine_middle = 0.0;
  const double period = clean.period();
  for (double t = 0.0; t < period; t += 0.005) {
    coarse = std::max(coarse, std::abs(a.levels()[0].value(t) + a.levels()[1].value(t) -
                                       b.levels()[0].value(t) - b.levels()[1].value(t)));
    double f = 0.0;
    for (std::size_t k = 2; k < std::min(a.level_count(), b.level_count()); ++k)
      f += a.levels()[k].value(t) - b.levels()[k].value(t);
    fine = std::max(fine, std::abs(f));
    if (t > 0.25 * period && t < 0.75 * period) fine_middle = std::max(fine_middle, std::abs(f));
  }
  // The ramp and the seam closure land in levels 0-1; least squares per level is not an
  // exact band split, so the detail levels pick up a few percent of the change.
  EXPECT_GT(coarse, 4.0);
  EXPECT_LT(fine, 0.1 * coarse);
  EXPECT_LT(fine_middle, 0.06 * coarse);
  std::cout << "[ ramp 8 deg ] coarse change " << coarse << " deg, fine change " << fine << " deg ("
            << fine_middle << " in the middle half)\n";
}

TEST(MultilevelLoop, BadInputIsNamed) {
  AsfSkeleton asf = make_synthetic_skeleton();
  AmcMotion amc = make_synthetic_motion(asf, SynthKind::walk, 1.0);
  const Clip clip(std::move(asf), std::move(amc));
  expect_invalid_argument(
      [&] {
        build_multilevel_loop(clip.skeleton, clip.raw, {0, 5, 0});
      },
      "at least 12");
  expect_invalid_argument(
      [&] {
        build_multilevel_loop(clip.skeleton, clip.raw, {50, 20, 0});
      },
      "window 50..20");
  expect_invalid_argument(
      [&] {
        build_multilevel_loop(clip.skeleton, clip.raw, {0, 9999, 0});
      },
      "window 0..9999");
  expect_invalid_argument(
      [&] {
        build_multilevel_loop(clip.skeleton, clip.raw, {0, 60, 0}, {.angle_tolerance = 0});
      },
      "settings.angle_tolerance");
  expect_invalid_argument(
      [&] {
        build_multilevel_loop(clip.skeleton, clip.raw, {0, 60, 0}, {.base_control_points = 2});
      },
      "settings.base_control_points");
}

// The numbers of docs/multilevel.md: single-level LoopClip vs multilevel loop on one window.
TEST(MultilevelLoop, ComparedWithTheSingleLevelLoopOnSharedClips) {
  MOCAP_REQUIRE_SHARED_DATA();
  // Fixed windows (the automatic search's choice may change): good cycles of the run and the
  // kicks, and the whole of 10_03, which is not cyclic.
  struct Case {
    const char* asf;
    const char* amc;
    std::size_t a, b;
  };
  for (const Case& one : {Case{"cmu_09/09-run.asf", "cmu_09/09_06-run.amc", 24, 112},
                          Case{"cmu_10/10.asf", "cmu_10/10_01.amc", 45, 105},
                          Case{"cmu_10/10.asf", "cmu_10/10_02.amc", 4, 96},
                          Case{"cmu_10/10.asf", "cmu_10/10_03.amc", 2, 357}}) {
    const std::string amc_path = one.amc;
    AsfSkeleton asf = read_asf_file(mocap::test::shared_mocap(one.asf));
    AmcMotion amc = read_amc_file(mocap::test::shared_mocap(one.amc), asf);
    const Clip clip(std::move(asf), std::move(amc));
    const LoopSettings settings;
    const LoopWindow window{one.a, one.b, 0.0};
    const LoopClip single = build_loop_clip(clip.skeleton, clip.raw, window, settings);
    const MultilevelLoop multi = build_multilevel_loop(clip.skeleton, clip.raw, window);
    const LoopQuality qs =
        measure_loop_quality(clip.skeleton, clip.raw, window.start_frame, window.end_frame,
                             single.period(), [&](double t, std::span<LocalPose> out) {
                               LoopSampleJob{&single, t, out}.Run();
                             });
    const LoopQuality qm =
        measure_loop_quality(clip.skeleton, clip.raw, window.start_frame, window.end_frame,
                             multi.period(), multilevel_pose(multi));
    std::size_t levels = 0;
    for (const MultilevelPeriodicSpline& c : multi.channels())
      levels = std::max(levels, c.level_count());
    std::cout << "[ " << amc_path << " ] window " << window.start_frame << ".." << window.end_frame
              << "\n  raw median: pos " << qs.raw_position << " vel " << qs.raw_velocity << " acc "
              << qs.raw_acceleration << "\n  single: seam pos " << qs.seam_position << " vel "
              << qs.seam_velocity << " acc " << qs.seam_acceleration << " | fidelity max "
              << qs.max_error << " rms " << qs.rms_error << "\n  multi:  seam pos "
              << qm.seam_position << " vel " << qm.seam_velocity << " acc " << qm.seam_acceleration
              << " | fidelity max " << qm.max_error << " rms " << qm.rms_error << " | cps "
              << multi.control_point_count() << " levels<= " << levels << "\n";
    // Both loops are C2 at the seam: jumps stay at the scale of an ordinary frame step.
    EXPECT_LT(qm.seam_position, 2.0 * qm.raw_position + 0.01) << amc_path;
    EXPECT_LT(qm.seam_velocity, 3.0 * qm.raw_velocity + 1.0) << amc_path;
    EXPECT_TRUE(std::isfinite(qm.max_error) && qm.max_error < 10.0) << amc_path;
  }
}

}  // namespace
}  // namespace mocap::motion
