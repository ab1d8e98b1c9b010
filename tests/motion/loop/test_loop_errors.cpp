// Impossible loop requests get errors that name what is wrong (the "Bad input"); the
// window checks themselves are in test_loop_search.cpp.

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include "mocap/motion/loop_builder.hpp"

#include <gtest/gtest.h>

#include "loop_test_support.hpp"

namespace mocap::motion::test {
namespace {

template <typename Exception, typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception";
  return {};
}

struct RunClip {
  LoadedClip loaded = synthetic_clip(SynthKind::run, 2.0);
  Skeleton skeleton{loaded.asf};
  RawClip raw{skeleton, loaded.motion};
};

TEST(LoopErrors, ToleranceMustBePositiveAndFinite) {
  const RunClip run;
  for (const double bad : {0.0, -0.01, std::nan(""), std::numeric_limits<double>::infinity()}) {
    LoopSettings angle;
    angle.angle_tolerance = bad;
    EXPECT_NE(error_of<std::invalid_argument>([&] {
                build_loop_clip(run.skeleton, run.raw, 10, 96, angle);
              }).find("angle_tolerance"),
              std::string::npos);
    LoopSettings length;
    length.length_tolerance = bad;
    EXPECT_NE(error_of<std::invalid_argument>([&] {
                build_loop_clip(run.skeleton, run.raw, 10, 96, length);
              }).find("length_tolerance"),
              std::string::npos);
  }
  LoopSettings blend;
  blend.search.seam_blend_seconds = -1.0;
  EXPECT_NE(error_of<std::invalid_argument>([&] {
              build_loop_clip(run.skeleton, run.raw, 10, 96, blend);
            }).find("seam_blend_seconds"),
            std::string::npos);
}

TEST(LoopErrors, OneFrameClip) {
  LoadedClip loaded = synthetic_clip(SynthKind::run, 2.0);
  loaded.motion.values.resize(loaded.motion.channels_per_frame);
  loaded.motion.frame_count = 1;
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const std::string automatic =
      error_of<std::invalid_argument>([&] { build_loop_clip(skeleton, raw, LoopSettings{}); });
  EXPECT_NE(automatic.find("1 frames"), std::string::npos) << automatic;
  const std::string explicit_window =
      error_of<std::invalid_argument>([&] { build_loop_clip(skeleton, raw, 0, 0); });
  EXPECT_NE(explicit_window.find("loop window 0:0"), std::string::npos) << explicit_window;
}

TEST(LoopErrors, WindowOutsideOrTooShortNamesTheFrames) {
  const RunClip run;
  const std::string outside =
      error_of<std::invalid_argument>([&] { build_loop_clip(run.skeleton, run.raw, 10, 5000); });
  EXPECT_NE(outside.find("10:5000 lies outside the clip"), std::string::npos) << outside;
  const std::string short_window =
      error_of<std::invalid_argument>([&] { build_loop_clip(run.skeleton, run.raw, 10, 15); });
  EXPECT_NE(short_window.find("the minimum is"), std::string::npos) << short_window;
}

TEST(LoopErrors, NothingLoopableGivesTheBestScore) {
  const RunClip run;
  LoopSettings strict;
  strict.search.max_score = 1e-9;
  const std::string message =
      error_of<std::runtime_error>([&] { build_loop_clip(run.skeleton, run.raw, strict); });
  EXPECT_NE(message.find("nothing loopable; the best window"), std::string::npos) << message;
  EXPECT_NE(message.find("scores"), std::string::npos) << message;
}

}  // namespace
}  // namespace mocap::motion::test
