// FittedClip: the world-space bound holds at every frame for the quantized runtime form,
// checked independently by sampling; storage accounting and the format-1 artefact.

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/fitted_clip_format.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

// Samples the fitted clip at every frame time and compares FK with the raw frame's FK.
double independent_max_world_error(const FittedClip& fitted, const RawClip& raw) {
  const Skeleton& skeleton = fitted.skeleton();
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> fitted_world(skeleton.bone_count());
  std::vector<WorldPose> raw_world(skeleton.bone_count());
  double worst = 0.0;
  for (std::size_t f = 0; f < raw.frame_count(); ++f) {
    const double time = raw.frame_time(f);
    EXPECT_TRUE((FittedSampleJob{&fitted, time, local}.Run()));
    EXPECT_TRUE((LocalToWorldJob{&skeleton, local, fitted_world}.Run()));
    EXPECT_TRUE((RawSampleJob{&raw, time, local}.Run()));
    EXPECT_TRUE((LocalToWorldJob{&skeleton, local, raw_world}.Run()));
    worst = std::max(worst, max_joint_distance(fitted_world, raw_world));
  }
  return worst;
}

void expect_world_bound(const LoadedClip& loaded, double tolerance) {
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{tolerance, 120.0});
  const FitReport& report = fitted.report();

  EXPECT_LE(report.max_tip_error, tolerance);
  EXPECT_GT(report.max_tip_error, 0.0);  // a real fit, not a copy of the samples
  EXPECT_LE(report.rms_tip_error, report.max_tip_error);
  EXPECT_LE(independent_max_world_error(fitted, raw), tolerance * (1.0 + 1e-9));

  EXPECT_EQ(report.frame_count, raw.frame_count());
  EXPECT_EQ(report.channel_count, skeleton.channel_count());
  EXPECT_EQ(report.raw_values, raw.frame_count() * skeleton.channel_count());
  EXPECT_EQ(report.raw_bytes, report.raw_values * 4);
  ASSERT_EQ(report.channels.size(), skeleton.channel_count());
  std::size_t control_points = 0;
  std::size_t code_bits = 0;
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    control_points += report.channels[c].control_points;
    code_bits += report.channels[c].control_points * report.channels[c].bits;
    EXPECT_EQ(report.channels[c].control_points, fitted.channels().channel(c).control_points);
    EXPECT_EQ(report.channels[c].bits, fitted.channels().channel(c).bits);
  }
  EXPECT_EQ(report.control_points, control_points);
  EXPECT_EQ(fitted.channels().packed_bits(), code_bits);
  // Bytes are the artefact's size: it holds the codes plus a descriptor per channel.
  EXPECT_EQ(report.bytes, encode_fitted_clip(fitted).size());
  EXPECT_GE(report.bytes, (code_bits + 7) / 8 + 13 * skeleton.channel_count());
  EXPECT_LT(report.bytes, report.raw_bytes);  // it compresses
}

TEST(FittedClip, SyntheticRunWithinWorldTolerance) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 2.0);
  expect_world_bound(loaded, 0.01);
  expect_world_bound(loaded, 0.0045);
}

struct SharedClipCase {
  const char* asf;
  const char* amc;
};

class SharedClipFit : public ::testing::TestWithParam<SharedClipCase> {};

TEST_P(SharedClipFit, WithinWorldToleranceAtEveryFrame) {
  MOCAP_REQUIRE_SHARED_DATA();
  const LoadedClip loaded = load_shared_clip(GetParam().asf, GetParam().amc);
  expect_world_bound(loaded, 0.01);
  expect_world_bound(loaded, 0.0045);
}

// The storage target: fewer bytes than the ACL anchor at 0.0045 (checked with the
// runtime form above; here the byte counts).
TEST(FittedClip, FewerBytesThanAclAnchorOnSharedClips) {
  MOCAP_REQUIRE_SHARED_DATA();
  struct Anchor {
    const char* asf;
    const char* amc;
    std::size_t acl_bytes;
  };
  for (const Anchor& anchor : {Anchor{"cmu_09/09-run.asf", "cmu_09/09_06-run.amc", 15068},
                               Anchor{"cmu_02/02.asf", "cmu_02/02_01.amc", 32655},
                               Anchor{"cmu_10/10.asf", "cmu_10/10_01.amc", 69915}}) {
    const LoadedClip loaded = load_shared_clip(anchor.asf, anchor.amc);
    const Skeleton skeleton(loaded.asf);
    const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.0045, 120.0});
    EXPECT_LT(fitted.report().bytes, anchor.acl_bytes) << anchor.amc;
    EXPECT_LE(fitted.report().max_tip_error, 0.0045) << anchor.amc;
  }
}

INSTANTIATE_TEST_SUITE_P(Cmu, SharedClipFit,
                         ::testing::Values(SharedClipCase{"cmu_09/09-run.asf",
                                                          "cmu_09/09_06-run.amc"},
                                           SharedClipCase{"cmu_02/02.asf", "cmu_02/02_01.amc"},
                                           SharedClipCase{"cmu_10/10.asf", "cmu_10/10_01.amc"}));

// Every shared clip that loads and has at least 2 frames: the bound at 0.01.
class EverySharedClipFit : public ::testing::TestWithParam<SharedClipCase> {};

TEST_P(EverySharedClipFit, WithinWorldToleranceAtEveryFrame) {
  MOCAP_REQUIRE_SHARED_DATA();
  const LoadedClip loaded = load_shared_clip(GetParam().asf, GetParam().amc);
  ASSERT_GE(loaded.motion.frame_count, 2u);
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const FittedClip fitted = fit_clip(skeleton, raw, FitSettings{0.01, 120.0});
  EXPECT_LE(fitted.report().max_tip_error, 0.01);
  EXPECT_LE(independent_max_world_error(fitted, raw), 0.01 * (1.0 + 1e-9));
}

INSTANTIATE_TEST_SUITE_P(
    Shared, EverySharedClipFit,
    ::testing::Values(
        SharedClipCase{"cmu_02/02.asf", "cmu_02/jumpbalance.amc"},
        SharedClipCase{"cmu_02/02.asf", "cmu_02/punchstrike.amc"},
        SharedClipCase{"cmu_07/07-walk.asf", "cmu_07/07_05-walk.amc"},
        SharedClipCase{"cmu_09/09-run.asf", "cmu_09/run_cyclic.amc"},
        SharedClipCase{"cmu_10/10.asf", "cmu_10/10_02.amc"},
        SharedClipCase{"cmu_10/10.asf", "cmu_10/10_03.amc"},
        SharedClipCase{"cmu_118/118.asf", "cmu_118/118_01.amc"},
        SharedClipCase{"cmu_118/118.asf", "cmu_118/118_10.amc"},
        SharedClipCase{"cmu_124/124.asf", "cmu_124/124_01.amc"},
        SharedClipCase{"cmu_124/124.asf", "cmu_124/124_03.amc"},
        SharedClipCase{"cmu_131/131-dance.asf", "cmu_131/131_04-dance.amc"},
        SharedClipCase{"cmu_131/131-dance.asf", "cmu_131/131_04-dance-be-N20.amc"},
        SharedClipCase{"cmu_64/64.asf", "cmu_64/64_01.amc"},
        SharedClipCase{"encadyma_motion-out/walk.asf", "encadyma_motion-out/walk_03.amc"},
        SharedClipCase{"encadyma_motion-out/moderndance.asf", "encadyma_motion-out/md_walk.amc"},
        SharedClipCase{"encadyma_motion-out/moderndance.asf", "encadyma_motion-out/md_02.amc"},
        SharedClipCase{"gsimchoni_mocap/lambada.asf", "gsimchoni_mocap/lambada.amc"},
        SharedClipCase{"gsimchoni_mocap/backflip.asf", "gsimchoni_mocap/backflip.amc"},
        SharedClipCase{"hdm05/HDM_dg.asf", "hdm05/HDM_dg_06-03_03_120.amc"},
        SharedClipCase{"cmu_09/09-run.asf", "dm_control/zeros.amc"}));

TEST(FittedClip, EncodedArtefactRoundTripsAndSamplesIdentically) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 1.5);
  const Skeleton skeleton(loaded.asf);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.0045, 120.0});
  const std::vector<std::uint8_t> bytes = encode_fitted_clip(fitted);
  ASSERT_EQ(bytes.size(), fitted.report().bytes);
  EXPECT_EQ(bytes[0], 'M');
  EXPECT_EQ(bytes[4], kFittedClipFormatVersion);
  const FittedClip decoded = decode_fitted_clip(skeleton, bytes);
  EXPECT_EQ(decoded.frame_count(), fitted.frame_count());
  EXPECT_EQ(decoded.fps(), fitted.fps());
  EXPECT_EQ(decoded.report().control_points, fitted.report().control_points);
  std::vector<LocalPose> a(skeleton.bone_count());
  std::vector<LocalPose> b(skeleton.bone_count());
  for (const double time : {0.0, 0.1234, 0.75, 1.4999, fitted.duration()}) {
    ASSERT_TRUE((FittedSampleJob{&fitted, time, a}.Run()));
    ASSERT_TRUE((FittedSampleJob{&decoded, time, b}.Run()));
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].rotation, b[i].rotation);
      EXPECT_EQ(a[i].translation, b[i].translation);
    }
  }
}

TEST(FittedClip, DecodeRejectsDamagedArtefacts) {
  const LoadedClip loaded = synthetic_clip(SynthKind::walk, 0.5);
  const Skeleton skeleton(loaded.asf);
  const std::vector<std::uint8_t> good =
      encode_fitted_clip(fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0}));
  const auto message = [&](std::vector<std::uint8_t> bytes) -> std::string {
    try {
      decode_fitted_clip(skeleton, bytes);
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "";
  };
  std::vector<std::uint8_t> bad = good;
  bad[0] = 'X';
  EXPECT_NE(message(bad).find("magic"), std::string::npos);
  bad = good;
  bad[4] = 9;
  EXPECT_NE(message(bad).find("version 9"), std::string::npos);
  bad = good;
  bad.pop_back();
  EXPECT_NE(message(bad).find("bytes of codes"), std::string::npos);
  bad = std::vector<std::uint8_t>(good.begin(), good.begin() + 10);
  EXPECT_NE(message(bad).find("truncated"), std::string::npos);
  bad = good;
  bad.push_back(0);
  EXPECT_NE(message(bad).find("bytes of codes"), std::string::npos);
  bad = good;
  bad[23 + 4] = 40;  // first channel's bit width
  EXPECT_NE(message(bad).find("bits per code"), std::string::npos);
}

TEST(FittedClip, DofSamplerAgreesWithPoseSampler) {
  const LoadedClip loaded = synthetic_clip(SynthKind::walk, 1.5);
  const Skeleton skeleton(loaded.asf);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});
  std::vector<double> channels(fitted.channel_count());
  std::vector<LocalPose> from_dofs(skeleton.bone_count());
  std::vector<LocalPose> sampled(skeleton.bone_count());
  for (const double time : {0.0, 0.013, 0.5, 1.2345, fitted.duration()}) {
    ASSERT_TRUE((FittedDofSampleJob{&fitted, time, channels}.Run()));
    ASSERT_TRUE((DofsToLocalJob{&skeleton, channels, fitted.angle_unit(), from_dofs}.Run()));
    ASSERT_TRUE((FittedSampleJob{&fitted, time, sampled}.Run()));
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
      EXPECT_NEAR(glm::dot(from_dofs[b].rotation, sampled[b].rotation), 1.0, 1e-12) << b;
      EXPECT_NEAR(glm::distance(from_dofs[b].translation, sampled[b].translation), 0.0, 1e-12);
    }
  }
}

TEST(FittedClip, AngleChannelsAreUnwrappedBeforeFitting) {
  // A yaw that keeps turning crosses +-180; fitted as stored it would swing through 0.
  LoadedClip loaded = synthetic_clip(SynthKind::walk, 1.0);
  const Skeleton skeleton(loaded.asf);
  const std::size_t yaw = 4;  // root order TX TY TZ RX RY RZ
  ASSERT_EQ(skeleton.channel_dofs()[yaw], Dof::ry);
  for (std::size_t f = 0; f < loaded.motion.frame_count; ++f) {
    const double turning = 150.0 + 100.0 * static_cast<double>(f) / 120.0;
    loaded.motion.values[f * loaded.motion.channels_per_frame + yaw] =
        std::remainder(turning, 360.0);
  }
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});
  EXPECT_LE(fitted.report().max_tip_error, 0.01);
  // Smooth in the unwrapped channel: few control points for a straight ramp.
  EXPECT_LE(fitted.report().channels[yaw].control_points, 40u);
}

TEST(FittedClip, SamplingClampsTimeAndRejectsBadJobs) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 1.0);
  const Skeleton skeleton(loaded.asf);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});
  std::vector<LocalPose> before(skeleton.bone_count());
  std::vector<LocalPose> at_start(skeleton.bone_count());
  ASSERT_TRUE((FittedSampleJob{&fitted, -5.0, before}.Run()));
  ASSERT_TRUE((FittedSampleJob{&fitted, 0.0, at_start}.Run()));
  EXPECT_EQ(before[0].translation, at_start[0].translation);

  std::vector<LocalPose> too_small(skeleton.bone_count() - 1);
  EXPECT_FALSE((FittedSampleJob{&fitted, 0.0, too_small}.Run()));
  EXPECT_FALSE((FittedSampleJob{nullptr, 0.0, before}.Run()));
  EXPECT_FALSE((FittedSampleJob{&fitted, std::nan(""), before}.Run()));
  std::vector<double> channels(fitted.channel_count() + 1);
  EXPECT_FALSE((FittedDofSampleJob{&fitted, 0.0, channels}.Run()));
}

}  // namespace
}  // namespace mocap::motion::test
