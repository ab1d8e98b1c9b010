#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"

namespace mocap::rig {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

RigConfig three_axis_rig(WatchdogAction action = WatchdogAction::hold) {
  RigConfig rig = parse_rig(R"([rig]
name = "three"
update_rate_hz = 100.0
watchdog_periods = 10
watchdog_action = "hold"
soft_start_speed_scale = 0.25
[transports.sim]
kind = "sim"
[[actuators]]
name = "a"
source = "a"
transport = "sim"
address = 0
protocol = "sim"
units = "deg"
min_position = -30.0
max_position = 60.0
max_velocity = 90.0
max_acceleration = 600.0
deadband = 0.5
home_position = 10.0
[[actuators]]
name = "b"
source = "b"
transport = "sim"
address = 1
protocol = "sim"
units = "rad"
scale = 0.0174532925199
offset = 0.2
invert = true
min_position = -1.0
max_position = 0.5
max_velocity = 2.0
max_acceleration = 5.0
home_position = 0.0
[[actuators]]
name = "c"
source = "c"
transport = "sim"
address = 2
protocol = "sim"
units = "counts"
scale = 100.0
min_position = 0
max_position = 4000
max_velocity = 20000
max_acceleration = 50000
deadband = 5
home_position = 2000
)",
                            "three.toml");
  rig.watchdog_action = action;
  return rig;
}

// Runs ticks of `dt` with the same pose until the predicate holds (or a cap is reached).
template <typename Done>
int run_until(SafetyEnvelope& envelope, const std::vector<double>& pose, double dt, Done done,
              int cap = 100000) {
  for (int i = 0; i < cap; ++i) {
    envelope.submit_pose(pose);
    envelope.tick(dt);
    if (done()) return i;
  }
  return cap;
}

TEST(SafetyEnvelope, DisarmedEmitsNoMotion) {
  SafetyEnvelope envelope(three_axis_rig());
  for (int i = 0; i < 50; ++i) {
    envelope.submit_pose(std::vector<double>{40.0, 10.0, 30.0});
    EnvelopeOutput out = envelope.tick(0.01);
    EXPECT_EQ(out.command, CommandKind::none);
    EXPECT_TRUE(out.setpoints.empty());
  }
  EXPECT_EQ(envelope.state(), EnvelopeState::disarmed);
}

TEST(SafetyEnvelope, SoftStartFromReportedPositionThenTracks) {
  SafetyEnvelope envelope(three_axis_rig());
  std::vector<std::optional<double>> reported{-20.0, std::nullopt, 100.0};
  ASSERT_TRUE(envelope.arm(reported));
  EXPECT_EQ(envelope.state(), EnvelopeState::soft_start);
  EXPECT_DOUBLE_EQ(envelope.commanded(0).position, -20.0);  // device-reported
  EXPECT_DOUBLE_EQ(envelope.commanded(1).position, 0.0);    // unknown: home
  EXPECT_DOUBLE_EQ(envelope.commanded(2).position, 100.0);

  // Soft start runs at 25 % of max velocity.
  double peak_speed = 0.0;
  const std::vector<double> pose{30.0, 0.0, 25.0};
  run_until(envelope, pose, 0.01, [&] {
    peak_speed = std::max(peak_speed, std::abs(envelope.commanded(0).velocity));
    return envelope.state() == EnvelopeState::tracking;
  });
  EXPECT_EQ(envelope.state(), EnvelopeState::tracking);
  EXPECT_LE(peak_speed, 0.25 * 90.0 + 1e-9);
  EXPECT_GT(peak_speed, 0.2 * 90.0);
  EXPECT_NEAR(envelope.commanded(0).position, 30.0, 0.5);
  EXPECT_NEAR(envelope.commanded(1).position, 0.2, 1e-6);  // offset + (-1)·scale·0
  EXPECT_NEAR(envelope.commanded(2).position, 2500.0, 5.0);

  // Tracking runs at full speed.
  peak_speed = 0.0;
  run_until(envelope, std::vector<double>{-25.0, 0.0, 25.0}, 0.01, [&] {
    peak_speed = std::max(peak_speed, std::abs(envelope.commanded(0).velocity));
    return std::abs(envelope.commanded(0).position + 25.0) < 1e-6;
  });
  EXPECT_NEAR(peak_speed, 90.0, 1e-6);
}

TEST(SafetyEnvelope, ArmRefusedWhenDeviceOutsideLimits) {
  SafetyEnvelope envelope(three_axis_rig());
  std::vector<std::optional<double>> reported{75.0, 0.0, 0.0};
  EXPECT_FALSE(envelope.arm(reported));
  EXPECT_EQ(envelope.state(), EnvelopeState::disarmed);
  EXPECT_TRUE(envelope.latched_faults() & fault::start_out_of_limits);
  EXPECT_TRUE(envelope.tick(0.01).raised & fault::start_out_of_limits);
  std::vector<std::optional<double>> nan_report{kNaN, 0.0, 0.0};
  EXPECT_FALSE(envelope.arm(nan_report));
}

TEST(SafetyEnvelope, NonFiniteInputHoldsLastSafeTargetAndRaisesFault) {
  SafetyEnvelope envelope(three_axis_rig());
  ASSERT_TRUE(envelope.arm());
  run_until(envelope, {20.0, 0.0, 20.0}, 0.01,
            [&] { return envelope.state() == EnvelopeState::tracking; });
  const double held = envelope.target(0);
  envelope.submit_pose(std::vector<double>{kNaN, -kInf, 1e300});
  EnvelopeOutput out = envelope.tick(0.01);
  EXPECT_TRUE(out.raised & fault::non_finite_input);
  EXPECT_DOUBLE_EQ(envelope.target(0), held);
  EXPECT_TRUE(std::isfinite(envelope.target(1)));
  EXPECT_DOUBLE_EQ(envelope.target(2), 4000.0);  // huge but finite: clamped to max
  EXPECT_TRUE(envelope.latched_faults() & fault::non_finite_input);
  envelope.clear_faults();
  EXPECT_EQ(envelope.latched_faults(), 0u);
}

TEST(SafetyEnvelope, DeadbandIgnoresSmallChanges) {
  SafetyEnvelope envelope(three_axis_rig());
  ASSERT_TRUE(envelope.arm());
  run_until(envelope, {20.0, 0.0, 20.0}, 0.01,
            [&] { return envelope.state() == EnvelopeState::tracking; });
  EXPECT_DOUBLE_EQ(envelope.target(0), 20.0);
  envelope.submit_pose(std::vector<double>{20.4, 0.0, 20.0});
  envelope.tick(0.01);
  EXPECT_DOUBLE_EQ(envelope.target(0), 20.0);
  envelope.submit_pose(std::vector<double>{20.6, 0.0, 20.0});
  envelope.tick(0.01);
  EXPECT_DOUBLE_EQ(envelope.target(0), 20.6);
}

TEST(SafetyEnvelope, WatchdogHoldDeceleratesThenDisables) {
  SafetyEnvelope envelope(three_axis_rig(WatchdogAction::hold));
  ASSERT_TRUE(envelope.arm());
  run_until(envelope, {-30.0, 0.0, 20.0}, 0.01,
            [&] { return envelope.state() == EnvelopeState::tracking; });
  // Start a fast move, then stop sending poses mid-way.
  for (int i = 0; i < 40; ++i) {
    envelope.submit_pose(std::vector<double>{60.0, 0.0, 20.0});
    envelope.tick(0.01);
  }
  ASSERT_GT(envelope.commanded(0).velocity, 50.0);
  int ticks_until_trip = 0;
  while (envelope.state() == EnvelopeState::tracking && ticks_until_trip < 100) {
    EnvelopeOutput out = envelope.tick(0.01);
    ++ticks_until_trip;
    if (envelope.state() != EnvelopeState::tracking) {
      EXPECT_TRUE(out.raised & fault::watchdog);
    }
  }
  EXPECT_EQ(ticks_until_trip, 10);  // the 10th period in a row without a new pose trips it
  const double stop_at = envelope.target(0);
  EXPECT_LT(stop_at, 60.0);
  bool saw_disable = false;
  for (int i = 0; i < 500 && envelope.state() == EnvelopeState::watchdog_stopping; ++i)
    saw_disable |= envelope.tick(0.01).command == CommandKind::disable;
  EXPECT_EQ(envelope.state(), EnvelopeState::watchdog_disabled);
  EXPECT_EQ(envelope.tick(0.01).command, CommandKind::disable);  // sent once
  EXPECT_NEAR(envelope.commanded(0).position, stop_at, 1e-4);
  // Poses resuming do not move it: it needs arm() again.
  envelope.submit_pose(std::vector<double>{0.0, 0.0, 20.0});
  EXPECT_EQ(envelope.tick(0.01).command, CommandKind::none);
  EXPECT_TRUE(envelope.arm());
  EXPECT_EQ(envelope.state(), EnvelopeState::soft_start);
}

// A late tick (the host stalled) is not a missing pose: the watchdog is about poses.
TEST(SafetyEnvelope, LateTickWithFreshPoseDoesNotTripWatchdog) {
  SafetyEnvelope envelope(three_axis_rig(WatchdogAction::hold));
  ASSERT_TRUE(envelope.arm());
  run_until(envelope, {-30.0, 0.0, 20.0}, 0.01,
            [&] { return envelope.state() == EnvelopeState::tracking; });
  // Stalls of 0.25 s and 1 s (timeout 0.1 s), each with a pose that arrived just before.
  for (double stall : {0.25, 1.0, 0.01, 0.5}) {
    envelope.submit_pose(std::vector<double>{-29.0, 0.0, 20.0});
    const EnvelopeOutput out = envelope.tick(stall);
    EXPECT_FALSE(out.raised & fault::watchdog) << "stall " << stall;
    EXPECT_EQ(envelope.state(), EnvelopeState::tracking) << "stall " << stall;
  }
  EXPECT_FALSE(envelope.latched_faults() & fault::watchdog);
  // The same stall with no pose in it does trip it.
  const EnvelopeOutput out = envelope.tick(0.25);
  EXPECT_TRUE(out.raised & fault::watchdog);
  EXPECT_NE(envelope.state(), EnvelopeState::tracking);  // at rest already: straight to disabled
}

// Poses missing over a few late ticks add up: 0.04 + 0.04 + 0.04 s > 0.1 s.
TEST(SafetyEnvelope, WatchdogAddsUpLateTicksWithoutPoses) {
  SafetyEnvelope envelope(three_axis_rig(WatchdogAction::hold));
  ASSERT_TRUE(envelope.arm());
  run_until(envelope, {-30.0, 0.0, 20.0}, 0.01,
            [&] { return envelope.state() == EnvelopeState::tracking; });
  envelope.tick(0.04);
  envelope.tick(0.04);
  EXPECT_EQ(envelope.state(), EnvelopeState::tracking);
  EXPECT_TRUE(envelope.tick(0.04).raised & fault::watchdog);
  EXPECT_NE(envelope.state(), EnvelopeState::tracking);
}

TEST(SafetyEnvelope, WatchdogHomeReturnsHome) {
  SafetyEnvelope envelope(three_axis_rig(WatchdogAction::home));
  ASSERT_TRUE(envelope.arm());
  run_until(envelope, {50.0, 10.0, 35.0}, 0.01,
            [&] { return envelope.state() == EnvelopeState::tracking; });
  for (int i = 0; i < 2000 && envelope.state() != EnvelopeState::watchdog_disabled; ++i)
    envelope.tick(0.01);
  EXPECT_EQ(envelope.state(), EnvelopeState::watchdog_disabled);
  EXPECT_NEAR(envelope.commanded(0).position, 10.0, 0.5);
  EXPECT_NEAR(envelope.commanded(1).position, 0.0, 1e-3);
  EXPECT_NEAR(envelope.commanded(2).position, 2000.0, 5.0);
}

TEST(SafetyEnvelope, EstopIsLatchedAndNeedsResetAndArm) {
  SafetyEnvelope envelope(three_axis_rig());
  ASSERT_TRUE(envelope.arm());
  envelope.submit_pose(std::vector<double>{20.0, 0.0, 20.0});
  EXPECT_EQ(envelope.tick(0.01).command, CommandKind::motion);
  envelope.estop();
  for (int i = 0; i < 20; ++i) {
    envelope.submit_pose(std::vector<double>{20.0, 0.0, 20.0});
    EnvelopeOutput out = envelope.tick(0.01);
    EXPECT_EQ(out.command, CommandKind::estop);
    EXPECT_TRUE(out.setpoints.empty());
    if (i == 0) {
      EXPECT_TRUE(out.raised & fault::estop);
    }
  }
  EXPECT_FALSE(envelope.arm());
  envelope.disarm();  // does not clear an e-stop
  EXPECT_EQ(envelope.state(), EnvelopeState::estopped);
  envelope.reset_estop();
  EXPECT_EQ(envelope.state(), EnvelopeState::disarmed);
  EXPECT_EQ(envelope.tick(0.01).command, CommandKind::none);
  EXPECT_TRUE(envelope.arm());
}

TEST(SafetyEnvelope, DisarmSendsDisableOnce) {
  SafetyEnvelope envelope(three_axis_rig());
  ASSERT_TRUE(envelope.arm());
  envelope.tick(0.01);
  envelope.disarm();
  EXPECT_EQ(envelope.tick(0.01).command, CommandKind::disable);
  EXPECT_EQ(envelope.tick(0.01).command, CommandKind::none);
}

TEST(SafetyEnvelope, WrongPoseSizeIsIgnoredWithFault) {
  SafetyEnvelope envelope(three_axis_rig());
  ASSERT_TRUE(envelope.arm());
  envelope.submit_pose(std::vector<double>{1.0});
  EXPECT_TRUE(envelope.tick(0.01).raised & fault::pose_size_mismatch);
}

// Property test: thousands of random (and adversarial) poses, random dt, random operator
// events. Every commanded position stays within limits, |Δpos| <= v_max·dt, |Δv| <= a_max·dt,
// and nothing moves while disarmed or e-stopped.
TEST(SafetyEnvelope, PropertyRandomPosesNeverBreakTheEnvelope) {
  const RigConfig rig = three_axis_rig();
  for (std::uint64_t seed : {1u, 2u, 3u, 42u, 1234u, 99991u}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_real_distribution<double> log_dt(std::log(1e-4), std::log(0.2));
    SafetyEnvelope envelope(rig);
    const std::size_t n = rig.actuators.size();
    std::vector<double> last_position(n), last_velocity(n, 0.0);
    bool have_last = false;
    std::vector<double> pose(n, 0.0);
    int motion_ticks = 0;

    for (int tick = 0; tick < 20000; ++tick) {
      // Operator events.
      const double event = unit(random);
      if (event < 0.002)
        envelope.estop();
      else if (event < 0.004)
        envelope.reset_estop();
      else if (event < 0.006)
        envelope.disarm();
      else if (event < 0.03 && !envelope.armed()) {
        std::vector<std::optional<double>> reported(n);
        for (std::size_t i = 0; i < n; ++i) {
          const ActuatorConfig& a = rig.actuators[i];
          if (unit(random) < 0.5)
            reported[i] = a.min_position + unit(random) * (a.max_position - a.min_position) *
                                               (unit(random) < 0.05 ? 1.5 : 1.0);
        }
        if (envelope.arm(reported)) {
          for (std::size_t i = 0; i < n; ++i) {
            last_position[i] = reported[i] ? *reported[i] : rig.actuators[i].home_position;
            last_velocity[i] = 0.0;
          }
          have_last = true;
        }
      }
      // Poses: usually plausible, sometimes adversarial, sometimes missing (watchdog).
      if (unit(random) < 0.9) {
        for (std::size_t i = 0; i < n; ++i) {
          const double kind = unit(random);
          if (kind < 0.03)
            pose[i] = kNaN;
          else if (kind < 0.05)
            pose[i] = kInf;
          else if (kind < 0.07)
            pose[i] = -kInf;
          else if (kind < 0.10)
            pose[i] = (unit(random) < 0.5 ? -1 : 1) * 1e300;
          else if (kind < 0.20)
            pose[i] = (unit(random) - 0.5) * 1e4;  // jumps
          else if (kind < 0.6)
            pose[i] += (unit(random) - 0.5) * 2.0;  // smooth-ish
        }
        envelope.submit_pose(pose);
      }
      const EnvelopeState before = envelope.state();
      const double dt = std::exp(log_dt(random));
      EnvelopeOutput out = envelope.tick(dt);

      if (before == EnvelopeState::disarmed || before == EnvelopeState::estopped ||
          before == EnvelopeState::watchdog_disabled) {
        ASSERT_NE(out.command, CommandKind::motion) << "motion while " << to_string(before);
        ASSERT_TRUE(out.setpoints.empty());
      }
      if (before == EnvelopeState::estopped) {
        ASSERT_EQ(out.command, CommandKind::estop);
      }
      if (out.command != CommandKind::motion) continue;
      ASSERT_TRUE(have_last);
      ASSERT_EQ(out.setpoints.size(), n);
      ++motion_ticks;
      for (std::size_t i = 0; i < n; ++i) {
        const ActuatorConfig& a = rig.actuators[i];
        const ActuatorSetpoint& sp = out.setpoints[i];
        const double range = a.max_position - a.min_position;
        ASSERT_TRUE(std::isfinite(sp.position) && std::isfinite(sp.velocity));
        ASSERT_GE(sp.position, a.min_position) << "tick " << tick << " actuator " << a.name;
        ASSERT_LE(sp.position, a.max_position) << "tick " << tick << " actuator " << a.name;
        const double eps = 1e-12 * range;
        ASSERT_LE(std::abs(sp.position - last_position[i]), a.max_velocity * dt * (1 + 1e-12) + eps)
            << "tick " << tick << " actuator " << a.name;
        ASSERT_LE(std::abs(sp.velocity - last_velocity[i]),
                  a.max_acceleration * dt * (1 + 1e-9) + 1e-9 * a.max_velocity + eps / dt)
            << "tick " << tick << " actuator " << a.name << " dt " << dt;
        // The reported velocity is the one the position moved with.
        ASSERT_NEAR(sp.velocity * dt, sp.position - last_position[i], eps + 1e-12 * range);
        last_position[i] = sp.position;
        last_velocity[i] = sp.velocity;
      }
    }
    EXPECT_GT(motion_ticks, 1000);  // the test really exercised motion
  }
}

}  // namespace
}  // namespace mocap::rig
