// Multilevel clips: the world-space bound, levels per joint, band-limited sampling and edits.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/multilevel_clip.hpp"
#include "mocap/motion/synth.hpp"
#include "multilevel_test_support.hpp"
#include "shared_data.hpp"

namespace mocap::motion {
namespace {

using mocap::test::expect_invalid_argument;

struct Fixture {
  AsfSkeleton asf;
  Skeleton skeleton;
  AmcMotion amc;
  RawClip raw;
  Fixture(AsfSkeleton a, AmcMotion m)
      : asf(std::move(a)), skeleton(asf), amc(std::move(m)), raw(skeleton, amc) {}
};

Fixture synthetic(SynthKind kind, double seconds) {
  AsfSkeleton asf = make_synthetic_skeleton();
  AmcMotion amc = make_synthetic_motion(asf, kind, seconds);
  return Fixture(std::move(asf), std::move(amc));
}

// Independent check: FK of the sampled multilevel pose against FK of each raw frame.
double world_error(const MultilevelClip& clip, const RawClip& raw,
                   std::span<const double> weights = {}) {
  const Skeleton& sk = clip.skeleton();
  std::vector<LocalPose> local(sk.bone_count());
  std::vector<WorldPose> a(sk.bone_count()), b(sk.bone_count());
  double worst = 0.0;
  for (std::size_t f = 0; f < raw.frame_count(); ++f) {
    EXPECT_TRUE((MultilevelSampleJob{&clip, raw.frame_time(f), weights, local}.Run()));
    LocalToWorldJob{&sk, local, a}.Run();
    LocalToWorldJob{&sk, raw.frame_pose(f), b}.Run();
    worst = std::max(worst, glm::distance(a[0].origin, b[0].origin));
    for (std::size_t i = 0; i < a.size(); ++i)
      worst = std::max(worst, glm::distance(a[i].tip, b[i].tip));
  }
  return worst;
}

TEST(MultilevelClip, MeetsTheWorldBoundOnTheSyntheticRun) {
  const Fixture fx = synthetic(SynthKind::run, 3.0);
  const MultilevelClip clip = fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = 0.01});
  const MultilevelFitReport& r = clip.report();
  EXPECT_LE(r.max_tip_error, 0.01);
  EXPECT_NEAR(world_error(clip, fx.raw), r.max_tip_error, 1e-9);
  EXPECT_EQ(r.coarse_control_points, 6u);  // 3 s / 1 s spans + 3
  ASSERT_EQ(r.channels.size(), fx.skeleton.channel_count());
  std::size_t most = 0;
  for (std::size_t c = 0; c < r.channels.size(); ++c) {
    EXPECT_EQ(r.channels[c].levels, clip.channels()[c].level_count());
    most = std::max(most, r.channels[c].levels);
  }
  EXPECT_GE(most, 3u);
  EXPECT_EQ(most, clip.max_level_count());
  // A joint's level count is the most any of its channels needed; dof-less bones have 0.
  const int femur = fx.skeleton.find_bone("lfemur");
  const int hip = fx.skeleton.find_bone("lhipjoint");
  ASSERT_GE(femur, 0);
  ASSERT_GE(hip, 0);
  EXPECT_GE(r.bone_levels[femur], 2u);
  EXPECT_EQ(r.bone_levels[hip], 0u);
  // Tighter tolerance never needs fewer levels.
  const MultilevelClip tight = fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = 0.001});
  EXPECT_LE(tight.report().max_tip_error, 0.001);
  std::size_t total = 0, total_tight = 0;
  for (std::size_t c = 0; c < r.channels.size(); ++c) {
    total += r.channels[c].levels;
    total_tight += tight.report().channels[c].levels;
  }
  EXPECT_GT(total_tight, total);
}

TEST(MultilevelClip, BandLimitedSamplingDropsDetail) {
  const Fixture fx = synthetic(SynthKind::walk, 3.0);
  const MultilevelClip clip = fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = 0.005});
  const std::vector<double> all(clip.max_level_count(), 1.0);
  EXPECT_NEAR(world_error(clip, fx.raw, all), clip.report().max_tip_error, 1e-9);
  const std::vector<double> low = {1.0, 1.0};
  const std::vector<double> lower = {1.0};
  const double e_low = world_error(clip, fx.raw, low);
  const double e_lower = world_error(clip, fx.raw, lower);
  EXPECT_GT(e_low, 10 * clip.report().max_tip_error);
  EXPECT_GT(e_lower, e_low);
  std::vector<double> channels(clip.channel_count()), weighted(clip.channel_count());
  ASSERT_TRUE((MultilevelDofSampleJob{&clip, 1.3, {}, channels}.Run()));
  ASSERT_TRUE((MultilevelDofSampleJob{&clip, 1.3, low, weighted}.Run()));
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const MultilevelBSpline& s = clip.channels()[c];
    EXPECT_DOUBLE_EQ(channels[c], s.value(1.3));
    EXPECT_DOUBLE_EQ(weighted[c], s.value(1.3, low));
  }
  EXPECT_FALSE((MultilevelSampleJob{&clip, NAN, {}, {}}.Run()));
}

TEST(MultilevelClip, EditsMoveTheGestureAndKeepTheDetail) {
  const Fixture fx = synthetic(SynthKind::walk, 3.0);
  const MultilevelClip clip = fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = 0.005});
  const std::size_t neck = find_channel(fx.skeleton, "upperneck", Dof::ry);
  const MultilevelClip turned = offset_low_band(clip, neck, 30.0);
  const std::size_t arm = find_channel(fx.skeleton, "lhumerus", Dof::ry);
  const MultilevelClip lowered = scale_low_band(clip, arm, 2, 0.5);
  const MultilevelBSpline& before = clip.channels()[arm];
  const MultilevelBSpline& after = lowered.channels()[arm];
  std::vector<double> high(after.level_count(), 1.0);
  high[0] = high[1] = 0.0;
  for (double t = 0.0; t <= clip.duration(); t += 0.05) {
    EXPECT_NEAR(turned.channels()[neck].value(t), clip.channels()[neck].value(t) + 30.0, 1e-9);
    EXPECT_NEAR(after.value(t, high), before.value(t, high), 1e-12);
    for (std::size_t c = 0; c < clip.channel_count(); ++c)
      if (c != neck) {
        EXPECT_EQ(turned.channels()[c].value(t), clip.channels()[c].value(t));
      }
  }
  expect_invalid_argument([&] { find_channel(fx.skeleton, "nosuchbone", Dof::rx); }, "nosuchbone");
  expect_invalid_argument([&] { find_channel(fx.skeleton, "lradius", Dof::rz); }, "lradius");
}

TEST(MultilevelClip, TransplantTakesLowFromOneAndHighFromTheOther) {
  const Fixture walk = synthetic(SynthKind::walk, 3.0);
  const Fixture run = synthetic(SynthKind::run, 2.0);
  const MultilevelClip a = fit_multilevel_clip(walk.skeleton, walk.raw, {.tolerance = 0.005});
  const MultilevelClip b = fit_multilevel_clip(run.skeleton, run.raw, {.tolerance = 0.005});
  const MultilevelClip mixed = transplant_high_bands(a, b, 2);
  EXPECT_EQ(mixed.frame_count(), a.frame_count());
  const std::size_t c = find_channel(walk.skeleton, "rfemur", Dof::rx);
  const std::vector<double> low = {1.0, 1.0};
  for (double u = 0.0; u <= 1.0; u += 0.02) {
    const double ta = u * a.duration(), tb = u * b.duration();
    EXPECT_NEAR(mixed.channels()[c].value(ta, low), a.channels()[c].value(ta, low), 1e-12);
    EXPECT_NEAR(mixed.channels()[c].value(ta) - mixed.channels()[c].value(ta, low),
                b.channels()[c].value(tb) - b.channels()[c].value(tb, low), 1e-9);
  }
}

TEST(MultilevelClip, BadSettingsAreNamed) {
  const Fixture fx = synthetic(SynthKind::walk, 1.0);
  expect_invalid_argument([&] { fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = -1}); },
                          "settings.tolerance");
  expect_invalid_argument(
      [&] { fit_multilevel_clip(fx.skeleton, fx.raw, {.coarse_span_seconds = 0}); },
      "settings.coarse_span_seconds");
  expect_invalid_argument([&] { fit_multilevel_clip(fx.skeleton, fx.raw, {.max_levels = 0}); },
                          "settings.max_levels");
  const MultilevelClip clip = fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = 0.05});
  expect_invalid_argument([&] { offset_low_band(clip, 999, 1.0); }, "channel 999");
}

TEST(MultilevelClip, SharedRunAndKickMeetTheBound) {
  MOCAP_REQUIRE_SHARED_DATA();
  for (const auto& [asf_path, amc_path] : {std::pair{"cmu_09/09-run.asf", "cmu_09/09_06-run.amc"},
                                           std::pair{"cmu_10/10.asf", "cmu_10/10_01.amc"}}) {
    AsfSkeleton asf = read_asf_file(mocap::test::shared_mocap(asf_path));
    AmcMotion amc = read_amc_file(mocap::test::shared_mocap(amc_path), asf);
    const Fixture fx(std::move(asf), std::move(amc));
    const MultilevelClip clip = fit_multilevel_clip(fx.skeleton, fx.raw, {.tolerance = 0.02});
    EXPECT_LE(clip.report().max_tip_error, 0.02) << amc_path;
    EXPECT_NEAR(world_error(clip, fx.raw), clip.report().max_tip_error, 1e-9) << amc_path;
    EXPECT_GE(clip.max_level_count(), 4u) << amc_path;
  }
}

}  // namespace
}  // namespace mocap::motion
