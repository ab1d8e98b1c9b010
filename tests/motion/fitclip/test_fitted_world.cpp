// FittedWorldJob (the decoded float SIMD evaluator) against the reference FittedSampleJob +
// LocalToWorldJob (double, quantized form): same world pose to within kFastEpsilon units at
// random times, frame times and the clamped ends; the world-space bound still holds with it.

#include <algorithm>
#include <cmath>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

// Documented in docs/splines.md ("Runtime form"): positions in ASF units, rotations as
// quaternion components.
constexpr double kFastEpsilon = 1e-4;

struct Difference {
  double position = 0.0;
  double rotation = 0.0;
};

Difference compare(std::span<const WorldPose> fast, std::span<const WorldPose> reference) {
  Difference d;
  for (std::size_t b = 0; b < fast.size(); ++b) {
    d.position = std::max({d.position, glm::distance(fast[b].origin, reference[b].origin),
                           glm::distance(fast[b].tip, reference[b].tip)});
    // q and -q are the same rotation; both evaluators compose the same way, so signs match.
    const glm::dquat e = fast[b].rotation - reference[b].rotation;
    d.rotation = std::max(d.rotation, std::sqrt(glm::dot(e, e)));
  }
  return d;
}

Difference max_difference(const FittedClip& fitted) {
  const Skeleton& skeleton = fitted.skeleton();
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> reference(skeleton.bone_count());
  std::vector<WorldPose> fast(skeleton.bone_count());
  std::vector<double> times;
  for (std::size_t f = 0; f < fitted.frame_count(); ++f) times.push_back(fitted.frame_time(f));
  std::mt19937_64 generator(7);
  std::uniform_real_distribution<double> random_time(0.0, fitted.duration());
  for (int i = 0; i < 2000; ++i) times.push_back(random_time(generator));
  times.insert(times.end(), {-1.0, 0.0, fitted.duration(), fitted.duration() + 5.0});
  Difference worst;
  for (const double time : times) {
    EXPECT_TRUE((FittedSampleJob{&fitted, time, local}.Run()));
    EXPECT_TRUE((LocalToWorldJob{&skeleton, local, reference}.Run()));
    EXPECT_TRUE((FittedWorldJob{&fitted, time, fast}.Run()));
    const Difference d = compare(fast, reference);
    worst.position = std::max(worst.position, d.position);
    worst.rotation = std::max(worst.rotation, d.rotation);
  }
  return worst;
}

void expect_matches_reference(const LoadedClip& loaded, double tolerance) {
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const FittedClip fitted = fit_clip(skeleton, raw, FitSettings{tolerance, 120.0});
  const Difference d = max_difference(fitted);
  EXPECT_LE(d.position, kFastEpsilon);
  EXPECT_LE(d.rotation, kFastEpsilon);
  EXPECT_GT(d.position + d.rotation, 0.0);  // float really is used: not the reference path
  // The bound, measured with the fast evaluator, holds up to the float difference.
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> raw_world(skeleton.bone_count());
  std::vector<WorldPose> fast(skeleton.bone_count());
  double worst = 0.0;
  for (std::size_t f = 0; f < raw.frame_count(); ++f) {
    EXPECT_TRUE((RawSampleJob{&raw, raw.frame_time(f), local}.Run()));
    EXPECT_TRUE((LocalToWorldJob{&skeleton, local, raw_world}.Run()));
    EXPECT_TRUE((FittedWorldJob{&fitted, raw.frame_time(f), fast}.Run()));
    worst = std::max(worst, max_joint_distance(fast, raw_world));
  }
  EXPECT_LE(worst, tolerance + kFastEpsilon);
  ::testing::Test::RecordProperty("max_position_difference", std::to_string(d.position));
  ::testing::Test::RecordProperty("max_rotation_difference", std::to_string(d.rotation));
}

TEST(FittedWorldJob, MatchesReferenceOnSyntheticGaits) {
  expect_matches_reference(synthetic_clip(SynthKind::run, 2.0), 0.01);
  expect_matches_reference(synthetic_clip(SynthKind::walk, 2.0), 0.0045);
}

struct SharedClipCase {
  const char* asf;
  const char* amc;
};

void PrintTo(const SharedClipCase& c, std::ostream* out) { *out << c.amc; }

class FittedWorldShared : public ::testing::TestWithParam<SharedClipCase> {};

TEST_P(FittedWorldShared, MatchesReference) {
  MOCAP_REQUIRE_SHARED_DATA();
  expect_matches_reference(load_shared_clip(GetParam().asf, GetParam().amc), 0.01);
}

INSTANTIATE_TEST_SUITE_P(
    Shared, FittedWorldShared,
    ::testing::Values(SharedClipCase{"cmu_09/09-run.asf", "cmu_09/09_06-run.amc"},
                      SharedClipCase{"cmu_02/02.asf", "cmu_02/02_01.amc"},
                      SharedClipCase{"cmu_10/10.asf", "cmu_10/10_01.amc"},
                      SharedClipCase{"gsimchoni_mocap/lambada.asf", "gsimchoni_mocap/lambada.amc"},
                      SharedClipCase{"gsimchoni_mocap/backflip.asf",
                                     "gsimchoni_mocap/backflip.amc"},
                      SharedClipCase{"hdm05/HDM_dg.asf", "hdm05/HDM_dg_06-03_03_120.amc"},
                      SharedClipCase{"cmu_131/131-dance.asf", "cmu_131/131_04-dance.amc"}));

// Dofs the CMU clips do not use: unusual axis orders, translation and length dofs on inner
// bones, more than one group per axis sequence.
TEST(FittedWorldJob, MatchesReferenceWithTranslationLengthAndAxisOrders) {
  LoadedClip loaded;
  loaded.asf = make_synthetic_skeleton();
  const auto set_dofs = [&](const char* name, std::vector<Dof> dofs) {
    const int b = loaded.asf.find_bone(name);
    ASSERT_GE(b, 0) << name;
    loaded.asf.bones[static_cast<std::size_t>(b)].dofs = std::move(dofs);
    loaded.asf.bones[static_cast<std::size_t>(b)].limits.clear();
  };
  set_dofs("lhumerus", {Dof::rz, Dof::rx, Dof::ry});
  set_dofs("rhumerus", {Dof::ry, Dof::rz});
  set_dofs("lowerback", {Dof::rx, Dof::ty, Dof::ry, Dof::tx, Dof::rz});
  set_dofs("rradius", {Dof::rx, Dof::l});
  set_dofs("head", {Dof::rz, Dof::tz});
  set_dofs("lhipjoint", {Dof::l});
  loaded.motion = make_synthetic_motion(loaded.asf, SynthKind::walk, 1.5);
  // Drive every channel the gait left at zero with a smooth signal of its own.
  const std::size_t channels = loaded.motion.channels_per_frame;
  for (std::size_t f = 0; f < loaded.motion.frame_count; ++f)
    for (std::size_t c = 0; c < channels; ++c) {
      double& value = loaded.motion.values[f * channels + c];
      if (value == 0.0) value = 4.0 * std::sin(0.05 * static_cast<double>(f) + 0.7 * c);
    }
  expect_matches_reference(loaded, 0.01);
}

TEST(FittedWorldJob, RejectsBadJobs) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 1.0);
  const Skeleton skeleton(loaded.asf);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});
  std::vector<WorldPose> world(skeleton.bone_count());
  std::vector<WorldPose> short_output(skeleton.bone_count() - 1);
  EXPECT_TRUE((FittedWorldJob{&fitted, 0.5, world}.Run()));
  EXPECT_FALSE((FittedWorldJob{nullptr, 0.5, world}.Run()));
  EXPECT_FALSE((FittedWorldJob{&fitted, std::nan(""), world}.Run()));
  EXPECT_FALSE((FittedWorldJob{&fitted, INFINITY, world}.Run()));
  EXPECT_FALSE((FittedWorldJob{&fitted, 0.5, short_output}.Run()));
  EXPECT_GT(fitted.decoded_bytes(), fitted.channels().total_control_points());
}

}  // namespace
}  // namespace mocap::motion::test
