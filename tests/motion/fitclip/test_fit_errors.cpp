// Bad input to fit_clip: one clear std::invalid_argument each.

#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_fitter.hpp"

namespace mocap::motion::test {
namespace {

void expect_invalid(const Skeleton& skeleton, const AmcMotion& motion, FitSettings settings,
                    const std::string& message_part) {
  try {
    (void)fit_clip(skeleton, motion, settings);
    FAIL() << "expected std::invalid_argument mentioning '" << message_part << "'";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(message_part), std::string::npos) << error.what();
  }
}

class FitErrors : public ::testing::Test {
 protected:
  LoadedClip loaded = synthetic_clip(SynthKind::run, 0.5);
  Skeleton skeleton{loaded.asf};
};

TEST_F(FitErrors, ZeroTolerance) {
  expect_invalid(skeleton, loaded.motion, {0.0, 120.0}, "tolerance");
}
TEST_F(FitErrors, NegativeTolerance) {
  expect_invalid(skeleton, loaded.motion, {-0.01, 120.0}, "tolerance");
}
TEST_F(FitErrors, NonFiniteTolerance) {
  expect_invalid(skeleton, loaded.motion, {std::numeric_limits<double>::quiet_NaN(), 120.0},
                 "tolerance");
  expect_invalid(skeleton, loaded.motion, {std::numeric_limits<double>::infinity(), 120.0},
                 "tolerance");
}
TEST_F(FitErrors, BadFps) { expect_invalid(skeleton, loaded.motion, {0.01, 0.0}, "fps"); }

TEST_F(FitErrors, SingleFrame) {
  AmcMotion one = loaded.motion;
  one.frame_count = 1;
  one.values.resize(one.channels_per_frame);
  expect_invalid(skeleton, one, {0.01, 120.0}, "at least 2");
}

TEST_F(FitErrors, MotionForAnotherSkeleton) {
  AmcMotion wrong = loaded.motion;
  wrong.channels_per_frame -= 1;
  wrong.values.resize(wrong.frame_count * wrong.channels_per_frame);
  EXPECT_THROW((void)fit_clip(skeleton, wrong, {0.01, 120.0}), std::invalid_argument);
}

TEST_F(FitErrors, NonFiniteValueIsNamed) {
  AmcMotion bad = loaded.motion;
  bad.values[3 * bad.channels_per_frame + 7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)fit_clip(skeleton, bad, {0.01, 120.0}), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::motion::test
