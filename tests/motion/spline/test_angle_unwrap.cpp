#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/spline_fit.hpp"

namespace mocap::motion {
namespace {

// Wraps into (-180, 180] the way mocap exporters store angles.
double wrap_degrees(double angle) {
  double wrapped = std::fmod(angle, 360.0);
  if (wrapped > 180.0) wrapped -= 360.0;
  if (wrapped <= -180.0) wrapped += 360.0;
  return wrapped;
}

TEST(AngleUnwrap, RecoversAYawThatTurnsManyTimes) {
  // 5.5 turns over 600 frames at up to ~6 degrees per frame, plus a wobble.
  std::vector<double> truth(600);
  for (std::size_t i = 0; i < truth.size(); ++i)
    truth[i] = 30.0 + 3.3 * static_cast<double>(i) + 20.0 * std::sin(0.05 * static_cast<double>(i));
  std::vector<double> wrapped(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) wrapped[i] = wrap_degrees(truth[i]);

  const std::vector<double> unwrapped = unwrap_angles(wrapped);
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR(unwrapped[i], truth[i], 1e-9) << i;
  for (std::size_t i = 1; i < unwrapped.size(); ++i)
    EXPECT_LE(std::abs(unwrapped[i] - unwrapped[i - 1]), 180.0);
}

TEST(AngleUnwrap, OnlyAddsWholeTurns) {
  std::vector<double> values = {170.0, -175.0, -160.0, 179.0, -179.5, 0.0, 720.5, -359.0};
  const std::vector<double> original = values;
  unwrap_angles_in_place(values);
  EXPECT_EQ(values[0], original[0]);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double turns = (values[i] - original[i]) / 360.0;
    EXPECT_NEAR(turns, std::round(turns), 1e-12) << i;
    if (i > 0) {
      EXPECT_LE(std::abs(values[i] - values[i - 1]), 180.0) << i;
    }
  }
  EXPECT_DOUBLE_EQ(values[1], 185.0);
}

TEST(AngleUnwrap, WorksInRadians) {
  const double turn = 2.0 * std::numbers::pi;
  std::vector<double> values = {3.0, -3.0, -2.9};
  unwrap_angles_in_place(values, turn);
  EXPECT_NEAR(values[1], -3.0 + turn, 1e-15);
  EXPECT_NEAR(values[2], -2.9 + turn, 1e-15);
}

TEST(AngleUnwrap, UnwrappedChannelFitsWithoutSwinging) {
  // A wrapped yaw fitted directly swings through the whole circle at each jump; unwrapped it
  // fits to well under a degree.
  std::vector<double> wrapped(480);
  for (std::size_t i = 0; i < wrapped.size(); ++i)
    wrapped[i] = wrap_degrees(2.0 * static_cast<double>(i));
  const std::vector<double> unwrapped = unwrap_angles(wrapped);
  const UniformSamples raw{0.0, 1.0 / 120.0, wrapped};
  const UniformSamples fixed{0.0, 1.0 / 120.0, unwrapped};
  EXPECT_GT(max_abs_error(fit_uniform(raw, 60), raw), 90.0);
  EXPECT_LT(max_abs_error(fit_uniform(fixed, 60), fixed), 1e-6);
}

TEST(AngleUnwrap, RejectsBadInput) {
  std::vector<double> with_nan = {0.0, NAN};
  try {
    unwrap_angles_in_place(with_nan);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("values[1]"), std::string::npos) << error.what();
  }
  std::vector<double> fine = {0.0, 1.0};
  EXPECT_THROW(unwrap_angles_in_place(fine, 0.0), std::invalid_argument);
  EXPECT_THROW(unwrap_angles_in_place(fine, INFINITY), std::invalid_argument);
  std::vector<double> empty;
  EXPECT_NO_THROW(unwrap_angles_in_place(empty));
}

}  // namespace
}  // namespace mocap::motion
