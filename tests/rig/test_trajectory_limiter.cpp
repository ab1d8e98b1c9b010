#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/rig/trajectory_limiter.hpp"

namespace mocap::rig {
namespace {

constexpr AxisLimits kLimits{-10.0, 20.0, 30.0, 100.0};

TEST(TrajectoryLimiter, ReachesTargetWithoutOvershoot) {
  TrajectoryLimiter limiter(kLimits);
  limiter.reset(0.0);
  double previous_velocity = 0.0;
  for (int i = 0; i < 2000; ++i) {
    AxisState state = limiter.step(15.0, 0.005);
    EXPECT_LE(state.position, 15.0 + 1e-12);
    EXPECT_LE(std::abs(state.velocity), 30.0 + 1e-9);
    EXPECT_LE(std::abs(state.velocity - previous_velocity), 100.0 * 0.005 + 1e-9);
    previous_velocity = state.velocity;
  }
  EXPECT_NEAR(limiter.state().position, 15.0, 1e-9);
  EXPECT_NEAR(limiter.state().velocity, 0.0, 1e-6);
}

TEST(TrajectoryLimiter, TimeOptimalProfileTakesExpectedTime) {
  // 0 -> 15 with v=30, a=100: accelerate 0.3 s (4.5 units), cruise 0.2 s, brake 0.3 s = 0.8 s.
  TrajectoryLimiter limiter(kLimits);
  limiter.reset(0.0);
  int steps = 0;
  while (std::abs(limiter.state().position - 15.0) > 1e-3 && steps < 10000) {
    limiter.step(15.0, 0.001);
    ++steps;
  }
  EXPECT_NEAR(steps * 0.001, 0.8, 0.02);
}

TEST(TrajectoryLimiter, TargetReversalBrakesThenReturns) {
  TrajectoryLimiter limiter(kLimits);
  limiter.reset(0.0);
  for (int i = 0; i < 100; ++i) limiter.step(20.0, 0.005);  // moving fast towards max
  ASSERT_GT(limiter.state().velocity, 20.0);
  double previous_velocity = limiter.state().velocity;
  for (int i = 0; i < 2000; ++i) {
    AxisState state = limiter.step(-10.0, 0.005);
    EXPECT_LE(std::abs(state.velocity - previous_velocity), 100.0 * 0.005 + 1e-9);
    EXPECT_GE(state.position, -10.0);
    EXPECT_LE(state.position, 20.0);
    previous_velocity = state.velocity;
  }
  EXPECT_NEAR(limiter.state().position, -10.0, 1e-9);
}

TEST(TrajectoryLimiter, RandomTargetsAndStepsKeepEveryBound) {
  std::mt19937_64 random(12345);
  std::uniform_real_distribution<double> target(-1e6, 1e6);
  std::uniform_real_distribution<double> log_dt(std::log(1e-5), std::log(0.5));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  TrajectoryLimiter limiter(kLimits);
  limiter.reset(5.0);
  for (int i = 0; i < 200000; ++i) {
    const AxisState before = limiter.state();
    const double dt = std::exp(log_dt(random));
    const double scale = unit(random) < 0.2 ? 0.25 : 1.0;
    const AxisState after = limiter.step(target(random), dt, scale);
    ASSERT_GE(after.position, kLimits.min_position);
    ASSERT_LE(after.position, kLimits.max_position);
    ASSERT_LE(std::abs(after.position - before.position),
              kLimits.max_velocity * dt * (1 + 1e-12) + 1e-12);
    ASSERT_LE(std::abs(after.velocity - before.velocity),
              kLimits.max_acceleration * dt * (1 + 1e-9) + 1e-9)
        << "step " << i << " dt " << dt;
    // The braking point stays inside the limits: the axis can always stop in time.
    ASSERT_GE(limiter.stopping_position(), kLimits.min_position - 1e-9);
    ASSERT_LE(limiter.stopping_position(), kLimits.max_position + 1e-9);
  }
}

TEST(TrajectoryLimiter, RejectsBadLimits) {
  EXPECT_THROW(TrajectoryLimiter(AxisLimits{1.0, 1.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(TrajectoryLimiter(AxisLimits{0.0, 1.0, 0.0, 1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::rig
