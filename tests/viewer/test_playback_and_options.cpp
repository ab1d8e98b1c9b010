// The viewer's playback clock, clip choice and option parsing (no display, no server).

#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "clip_choice.hpp"
#include "playback.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {
namespace {

ClipSummary looping_clip() { return {"run", 2.0, true, 0.8}; }
ClipSummary plain_clip() { return {"walk", 3.0, false, 0.0}; }

TEST(Playback, RawAndFitWrapAtTheClipEndInBothDirections) {
  Playback playback;
  playback.set_clip(plain_clip(), SampleMode::fit);
  playback.advance(2.5);
  EXPECT_NEAR(playback.time(), 2.5, 1e-12);
  playback.advance(1.0);
  EXPECT_NEAR(playback.time(), 0.5, 1e-12);
  playback.speed = -1.0;
  playback.advance(1.0);
  EXPECT_NEAR(playback.time(), 2.5, 1e-12);
  EXPECT_EQ(playback.cycle(), 0);
  EXPECT_DOUBLE_EQ(playback.scrub_length(), 3.0);
}

TEST(Playback, LoopRunsOnAndCountsCycles) {
  Playback playback;
  playback.set_clip(looping_clip(), SampleMode::loop);
  playback.speed = 2.0;
  playback.advance(2.1);  // 4.2 s of clip time: five whole 0.8 s cycles
  EXPECT_NEAR(playback.time(), 4.2, 1e-12);
  EXPECT_EQ(playback.cycle(), 5);
  EXPECT_DOUBLE_EQ(playback.scrub_length(), 0.8);
  playback.seek(-0.1);
  EXPECT_EQ(playback.cycle(), -1);
}

TEST(Playback, PausedDoesNotMoveAndNonFiniteSeeksAreIgnored) {
  Playback playback;
  playback.set_clip(plain_clip(), SampleMode::raw);
  playback.seek(1.0);
  playback.playing = false;
  playback.advance(5.0);
  EXPECT_DOUBLE_EQ(playback.time(), 1.0);
  playback.seek(std::numeric_limits<double>::quiet_NaN());
  EXPECT_DOUBLE_EQ(playback.time(), 1.0);
}

TEST(Playback, LoopModeIsRefusedForAClipWithoutALoop) {
  Playback playback;
  playback.set_clip(plain_clip(), SampleMode::fit);
  playback.set_mode(SampleMode::loop);
  EXPECT_EQ(playback.mode(), SampleMode::fit);
  playback.set_mode(SampleMode::raw);
  EXPECT_EQ(playback.mode(), SampleMode::raw);
}

TEST(ClipChoice, DefaultsToTheFirstClipAndItsBestMode) {
  const std::vector<ClipSummary> clips{looping_clip(), plain_clip()};
  const ClipChoice first = choose_clip(clips, "", std::nullopt);
  EXPECT_EQ(first.clip.name, "run");
  EXPECT_EQ(first.mode, SampleMode::loop);
  const ClipChoice walk = choose_clip(clips, "walk", std::nullopt);
  EXPECT_EQ(walk.mode, SampleMode::fit);
  EXPECT_EQ(choose_clip(clips, "run", SampleMode::raw).mode, SampleMode::raw);
}

TEST(ClipChoice, UnknownClipNamesTheKnownOnes) {
  const std::vector<ClipSummary> clips{looping_clip(), plain_clip()};
  try {
    choose_clip(clips, "jump", std::nullopt);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("\"jump\""), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("run, walk"), std::string::npos) << error.what();
  }
  EXPECT_THROW(choose_clip({}, "", std::nullopt), std::runtime_error);
  EXPECT_THROW(choose_clip(clips, "walk", SampleMode::loop), std::runtime_error);
}

TEST(ViewerOptions, ParsesSizesAndRejectsBadOnes) {
  EXPECT_EQ(parse_size("640x480"), std::make_pair(640, 480));
  for (const char* bad :
       {"640", "640x", "x480", "640x480x2", "10x10", "640X480", "-640x480", "99999x480", "640x48o"})
    EXPECT_THROW(parse_size(bad), std::invalid_argument) << bad;
  EXPECT_EQ(parse_sample_mode("loop"), SampleMode::loop);
  EXPECT_EQ(parse_sample_mode("Loop"), std::nullopt);
}

}  // namespace
}  // namespace mocap::viewer
