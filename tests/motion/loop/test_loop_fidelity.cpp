// The loop stays faithful to the recording: over the first cycle every joint is within the
// seam cross-fade's share of the A/B mismatch at that point of the cycle, plus what the curve
// fit tolerances allow (docs/looping.md, "How far the loop is from the recording").

#include <cmath>
#include <cstdio>
#include "mocap/motion/loop_builder.hpp"

#include <gtest/gtest.h>

#include "loop_test_support.hpp"

namespace mocap::motion::test {
namespace {

// Nonlinearity allowance: the blend is linear in channel space, the mismatch is measured in
// world space; to first order they agree (factor 1).
constexpr double kMismatchFactor = 1.25;

struct Loaded {
  LoadedClip loaded;
  Skeleton skeleton;
  RawClip raw;
  explicit Loaded(LoadedClip clip, double fps = RawClip::kDefaultFps)
      : loaded(std::move(clip)), skeleton(loaded.asf), raw(skeleton, loaded.motion, fps) {}
};

// The synthetic run at 120 fps, with a slow drift added to the left hip so that no window
// closes exactly: the seam has a real mismatch to cross-fade.
Loaded drifting_synthetic_run() {
  LoadedClip loaded;
  loaded.asf = make_synthetic_skeleton();
  loaded.motion = make_synthetic_motion(loaded.asf, SynthKind::run, 3.0, 120.0);
  const Skeleton skeleton(loaded.asf);
  std::size_t channel = 0;
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (loaded.asf.bones[b].name == "lfemur") channel = skeleton.bone(b).channel_offset;
  EXPECT_GT(channel, 0u);
  for (std::size_t f = 0; f < loaded.motion.frame_count; ++f)
    loaded.motion.values[f * loaded.motion.channels_per_frame + channel] +=
        6.0 * static_cast<double>(f) / 120.0;  // degrees per second
  return Loaded(std::move(loaded), 120.0);
}

void expect_faithful(const Loaded& clip, const LoopClip& loop, const LoopSettings& settings,
                     const char* name) {
  ASSERT_TRUE(loop.report().seam_crossfade) << name;
  const CycleDeviation d =
      measure_cycle_deviation(clip.skeleton, clip.raw, loop, settings, kMismatchFactor);
  std::printf(
      "%s: window %zu:%zu, max deviation %.3f (in blend %.3f, outside %.4f), "
      "max mismatch in blend %.3f, worst deviation / bound %.3f\n",
      name, loop.report().start_frame, loop.report().end_frame, d.worst, d.worst_blend,
      d.worst_outside, d.worst_mismatch, d.worst_excess);
  EXPECT_LE(d.worst_excess, 1.0) << name;
  EXPECT_GT(d.worst_blend, 0.0) << name;
}

TEST(LoopFidelity, SyntheticRunWithDriftStaysWithinTheBound) {
  const Loaded run = drifting_synthetic_run();
  const LoopSettings settings;
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, 20, 20 + 86, settings);
  expect_faithful(run, loop, settings, "synthetic run + drift");
}

TEST(LoopFidelity, BoundIsTightEnoughToFail) {
  // Without the mismatch allowance the blend region exceeds the fit-only bound: the
  // measurement sees the cross-fade (so a loop that moved joints further would fail too).
  const Loaded run = drifting_synthetic_run();
  const LoopSettings settings;
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, 20, 20 + 86, settings);
  const CycleDeviation d = measure_cycle_deviation(run.skeleton, run.raw, loop, settings, 0.0);
  EXPECT_GT(d.worst_excess, 1.0);
}

TEST(LoopFidelity, RunOnRealDataStaysWithinTheBound) {
  MOCAP_REQUIRE_SHARED_DATA();
  const Loaded run(load_shared_clip("cmu_09/09-run.asf", "cmu_09/09_06-run.amc"));
  const LoopSettings settings;
  const LoopClip loop = build_loop_clip(run.skeleton, run.raw, settings);
  expect_faithful(run, loop, settings, "09_06-run auto");
}

}  // namespace
}  // namespace mocap::motion::test
