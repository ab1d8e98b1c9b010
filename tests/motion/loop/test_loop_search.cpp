// Loop window search and explicit windows: scores, and one clear error per bad input.

#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "../fitclip/fitclip_test_support.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/loop_search.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

template <typename Error, typename Fn>
void expect_error(Fn&& fn, const std::string& message_part) {
  try {
    fn();
    FAIL() << "expected an exception mentioning '" << message_part << "'";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(message_part), std::string::npos) << error.what();
  }
}

class LoopSearch : public ::testing::Test {
 protected:
  LoadedClip loaded = synthetic_clip(SynthKind::run, 3.0);
  Skeleton skeleton{loaded.asf};
  RawClip raw{skeleton, loaded.motion};
};

TEST_F(LoopSearch, FindsTheSyntheticStride) {
  LoopSearchOptions score_only;
  score_only.calm_seam_fraction = 0.0;
  const LoopWindow window = find_loop_window(skeleton, raw, score_only);
  const double stride_frames = synth_stride_seconds(SynthKind::run) * 120.0;
  const double length = static_cast<double>(window.end_frame - window.start_frame);
  // One stride (or two, if the clip allows): the nearest whole number of frames.
  const double strides = std::round(length / stride_frames);
  EXPECT_GE(strides, 1.0);
  EXPECT_NEAR(length, strides * stride_frames, 1.0);
  // A shifted window (half a stride off) scores far worse.
  const LoopWindow off =
      score_loop_window(skeleton, raw, window.start_frame,
                        window.start_frame + static_cast<std::size_t>(stride_frames * 1.5));
  EXPECT_GT(off.score, 10.0 * window.score);
  // With calm seams (the default) still close to a whole stride, at a slightly worse score.
  const LoopWindow calm = find_loop_window(skeleton, raw);
  EXPECT_GE(calm.score, window.score);
  EXPECT_LT(calm.score, off.score);
}

TEST_F(LoopSearch, ExplicitWindowScoreMatchesSearch) {
  const LoopWindow best = find_loop_window(skeleton, raw);
  const LoopWindow again = score_loop_window(skeleton, raw, best.start_frame, best.end_frame);
  EXPECT_DOUBLE_EQ(again.score, best.score);
}

TEST_F(LoopSearch, WindowOutsideTheClip) {
  expect_error<std::invalid_argument>(
      [&] { (void)score_loop_window(skeleton, raw, 10, raw.frame_count()); }, "outside the clip");
}

TEST_F(LoopSearch, ReversedWindow) {
  expect_error<std::invalid_argument>([&] { (void)score_loop_window(skeleton, raw, 100, 20); },
                                      "must come after");
}

TEST_F(LoopSearch, WindowShorterThanMinimum) {
  expect_error<std::invalid_argument>([&] { (void)score_loop_window(skeleton, raw, 10, 40); },
                                      "the minimum is 60 frames");
  expect_error<std::invalid_argument>([&] { (void)build_loop_clip(skeleton, raw, 10, 40); },
                                      "minimum");
}

TEST_F(LoopSearch, ClipShorterThanMinimumCycle) {
  LoopSearchOptions options;
  options.min_cycle_seconds = 5.0;
  expect_error<std::invalid_argument>([&] { (void)find_loop_window(skeleton, raw, options); },
                                      "too short");
}

TEST_F(LoopSearch, NothingLoopableNamesTheBestScore) {
  LoopSearchOptions options;
  options.max_score = 1e-9;
  expect_error<std::runtime_error>([&] { (void)find_loop_window(skeleton, raw, options); },
                                   "best window");
}

TEST_F(LoopSearch, BadOptions) {
  LoopSearchOptions options;
  options.min_cycle_seconds = 0.0;
  expect_error<std::invalid_argument>([&] { (void)find_loop_window(skeleton, raw, options); },
                                      "min_cycle_seconds");
  options = {};
  options.velocity_weight = -1.0;
  expect_error<std::invalid_argument>([&] { (void)find_loop_window(skeleton, raw, options); },
                                      "velocity_weight");
  LoopSettings settings;
  settings.angle_tolerance = 0.0;
  expect_error<std::invalid_argument>(
      [&] { (void)build_loop_clip(skeleton, raw, 0, 90, settings); }, "angle_tolerance");
}

TEST(LoopSearchRealData, RunWindowIsLongEnoughWithAGoodScore) {
  MOCAP_REQUIRE_SHARED_DATA();
  const LoadedClip loaded = load_shared_clip("cmu_09/09-run.asf", "cmu_09/09_06-run.amc");
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  LoopSearchOptions options;
  options.calm_seam_fraction = 0.0;  // score only; calm seams trade a little score
  const LoopWindow window = find_loop_window(skeleton, raw, options);
  EXPECT_FALSE(window.calm_seam);
  const LoopWindow calm = find_loop_window(skeleton, raw, LoopSearchOptions{});
  EXPECT_TRUE(calm.calm_seam);
  EXPECT_GE(calm.score, window.score);
  EXPECT_LT(calm.score, LoopSearchOptions{}.max_score);
  EXPECT_GE(static_cast<double>(window.end_frame - window.start_frame) / raw.fps(),
            options.min_cycle_seconds);
  EXPECT_LT(window.end_frame, raw.frame_count());
  // Good: well below a typical pose difference within the clip (frames half a cycle apart).
  const LoopWindow half = score_loop_window(
      skeleton, raw, window.start_frame,
      window.start_frame + 70 < raw.frame_count() ? window.start_frame + 70 : window.end_frame);
  std::printf("09_06-run auto window %zu:%zu score %.4f\n", window.start_frame, window.end_frame,
              window.score);
  EXPECT_LT(window.score, 1.0);
  if (half.end_frame != window.end_frame) {
    EXPECT_GT(half.score, window.score);
  }
}

}  // namespace
}  // namespace mocap::motion::test
