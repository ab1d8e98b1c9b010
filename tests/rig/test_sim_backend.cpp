#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/channel_mapping.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "mocap/rig/sim/servo_model.hpp"
#include "mocap/rig/sim/sim_backend.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig {
namespace {

TEST(ServoModel, FirstOrderLagReachesSixtyThreePercentAtTimeConstant) {
  sim::ServoModel servo({0.1, 1e6, 1e9, 0.0}, 0.0);
  servo.set_enabled(true);
  servo.set_target(10.0);
  servo.step(0.1);
  EXPECT_NEAR(servo.output_position(), 10.0 * (1.0 - std::exp(-1.0)), 0.05);
  servo.step(1.0);
  EXPECT_NEAR(servo.output_position(), 10.0, 1e-3);
}

TEST(ServoModel, VelocityAndAccelerationLimits) {
  sim::ServoModel servo({0.001, 5.0, 20.0, 0.0}, 0.0);
  servo.set_enabled(true);
  servo.set_target(100.0);
  servo.step(0.1);
  EXPECT_NEAR(servo.velocity(), 2.0, 1e-6);  // a·t
  servo.step(1.0);
  EXPECT_NEAR(servo.velocity(), 5.0, 1e-9);  // v_max
}

TEST(ServoModel, BacklashDelaysOutputOnReversal) {
  sim::ServoModel servo({0.005, 100.0, 1e5, 1.0}, 0.0);
  servo.set_enabled(true);
  servo.set_target(5.0);
  servo.step(1.0);
  EXPECT_NEAR(servo.motor_position(), 5.0, 1e-6);
  EXPECT_NEAR(servo.output_position(), 4.5, 1e-6);  // output trails by half the dead zone
  servo.set_target(4.2);  // reversal smaller than the backlash: output does not move
  servo.step(1.0);
  EXPECT_NEAR(servo.output_position(), 4.5, 1e-6);
  servo.set_target(3.0);
  servo.step(1.0);
  EXPECT_NEAR(servo.output_position(), 3.5, 1e-6);
  EXPECT_NEAR(servo.tracking_error(), -0.5, 1e-6);
}

TEST(ServoModel, DisabledServoDoesNotMove) {
  sim::ServoModel servo({0.01, 10.0, 100.0, 0.0}, 1.0);
  servo.set_target(5.0);
  servo.step(1.0);
  EXPECT_DOUBLE_EQ(servo.output_position(), 1.0);
}

// Runs `body` in a child process; true when it returned within `timeout` (a hang is killed).
bool returns_within(std::chrono::milliseconds timeout, const std::function<void()>& body) {
  const pid_t child = ::fork();
  if (child == 0) {
    body();
    ::_exit(0);
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(child, &status, WNOHANG) == child) return WIFEXITED(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(child, SIGKILL);
  ::waitpid(child, &status, 0);
  return false;
}

// A step of any length costs a bounded time and ends where a long step must: at the target.
// (1e300 s is what a rate of 1e-300 Hz asked for: `dt -= 1 ms` never brought it down.)
TEST(ServoModel, HugeStepsReturnAndSettle) {
  for (const double dt : {1e300, 3600.0, 1.7e308}) {
    SCOPED_TRACE(dt);
    EXPECT_TRUE(returns_within(std::chrono::seconds(5),
                               [dt] {
                                 sim::ServoModel servo({0.02, 10.0, 100.0, 0.5}, 0.0);
                                 servo.set_enabled(true);
                                 servo.set_target(5.0);
                                 servo.step(dt);
                               }))
        << "step(" << dt << ") did not return within 5 s";
    sim::ServoModel servo({0.02, 10.0, 100.0, 0.5}, 0.0);
    servo.set_enabled(true);
    servo.set_target(5.0);
    const auto started = std::chrono::steady_clock::now();
    servo.step(dt);
    EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::milliseconds(100));
    EXPECT_NEAR(servo.motor_position(), 5.0, 1e-9);
    EXPECT_NEAR(servo.output_position(), 4.75, 1e-9);  // half the backlash behind
    EXPECT_TRUE(std::isfinite(servo.velocity()));
  }
  // A normal period is integrated in 1 ms sub-steps exactly as before.
  sim::ServoModel a({0.02, 10.0, 100.0, 0.0}, 0.0), b({0.02, 10.0, 100.0, 0.0}, 0.0);
  a.set_enabled(true);
  b.set_enabled(true);
  a.set_target(5.0);
  b.set_target(5.0);
  a.step(0.005);
  for (int i = 0; i < 5; ++i) b.step(0.001);
  EXPECT_DOUBLE_EQ(a.motor_position(), b.motor_position());
}

// Runs the whole chain (mapping -> envelope -> codec -> sim device -> decode) in-process.
class SimLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    rig_ = parse_rig(test::all_protocols_rig_toml(), "all.toml");
    initial_ = {20.0, -10.0, 3000.0, 100.0, 1600.0, 0.5};
    backend_ = std::make_unique<sim::SimBackend>(rig_, initial_);
    envelope_ = std::make_unique<SafetyEnvelope>(rig_);
    mapping_ = std::make_unique<ChannelMapping>(rig_, layout_);
  }

  void arm() {
    backend_->open();
    backend_->arm();
    backend_->advance(0.01);
    feedback_ = backend_->read_feedback();
    ASSERT_TRUE(envelope_->arm(reported_positions(feedback_, rig_.actuators.size())));
  }

  void run(const std::vector<double>& channels, int ticks, double dt = 0.01) {
    for (int i = 0; i < ticks; ++i) {
      envelope_->submit_pose(mapping_->combine(channels));
      apply(envelope_->tick(dt), *backend_);
      backend_->advance(dt);
      feedback_ = backend_->read_feedback();
    }
  }

  const ActuatorFeedback* feedback_for(std::size_t actuator) const {
    for (const ActuatorFeedback& item : feedback_)
      if (item.actuator == actuator) return &item;
    return nullptr;
  }

  RigConfig rig_;
  std::vector<double> initial_;
  const std::vector<std::string> layout_{"a.rx", "b.ry", "c.rz"};
  std::unique_ptr<sim::SimBackend> backend_;
  std::unique_ptr<SafetyEnvelope> envelope_;
  std::unique_ptr<ChannelMapping> mapping_;
  std::vector<ActuatorFeedback> feedback_;
};

TEST_F(SimLoop, FeedbackDecodesDevicePositionsBeforeMotion) {
  arm();
  // ODrive (encoder estimates), MIT (reply to enter motor mode), CiA 402 (TPDO) and sim
  // report positions; the HID board reports none, and a Maestro channel that is not yet
  // generating pulses reports position 0 (unknown).
  ASSERT_NE(feedback_for(0), nullptr);
  EXPECT_NEAR(*feedback_for(0)->position, 20.0, 1e-4);
  EXPECT_NEAR(*feedback_for(1)->position, -10.0, 25.0 / 65535 * 57.3);  // one 16-bit step
  EXPECT_NEAR(*feedback_for(2)->position, 3000.0, 0.5);
  EXPECT_FALSE(feedback_for(3)->position.has_value());
  EXPECT_FALSE(feedback_for(4)->position.has_value());
  EXPECT_NEAR(*feedback_for(5)->position, 0.5, 1e-9);
  for (std::size_t i = 0; i < rig_.actuators.size(); ++i)
    EXPECT_EQ(backend_->device_enabled(i), rig_.actuators[i].protocol != Protocol::hid &&
                                               rig_.actuators[i].protocol != Protocol::maestro)
        << rig_.actuators[i].name;
  // Soft start begins where the devices are (HID: at home).
  EXPECT_NEAR(envelope_->commanded(0).position, 20.0, 1e-4);
  EXPECT_NEAR(envelope_->commanded(2).position, 3000.0, 0.5);
  EXPECT_DOUBLE_EQ(envelope_->commanded(3).position, 100.0);
  EXPECT_DOUBLE_EQ(envelope_->commanded(4).position, 1500.0);
}

TEST_F(SimLoop, ServosTrackPosesThroughEveryProtocol) {
  arm();
  const std::vector<double> channels{30.0, 40.0, -20.0};  // a.rx, b.ry, c.rz
  run(channels, 600);
  ASSERT_EQ(envelope_->state(), EnvelopeState::tracking);
  const std::vector<double> expected{30.0,          -(0.5 * 30 + 0.5 * 40), 4000.0,
                                     100.0 - 200.0, 1500.0 - 200.0,         30.0 * 0.0174532925};
  const std::vector<double> tolerance{0.05, 0.05, 2.0, 1.0, 0.5, 1e-3};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE(rig_.actuators[i].name);
    EXPECT_NEAR(envelope_->commanded(i).position, expected[i], tolerance[i]);
    EXPECT_NEAR(backend_->servo(i).output_position(), expected[i], tolerance[i]);
    EXPECT_LT(std::abs(backend_->servo(i).tracking_error()), tolerance[i]);
    const ActuatorFeedback* item = feedback_for(i);
    ASSERT_NE(item, nullptr);
    if (item->position) {
      EXPECT_NEAR(*item->position, expected[i], tolerance[i]);
    }
  }
  EXPECT_TRUE(backend_->poll_faults().empty());
}

TEST_F(SimLoop, WireCarriesTheRealProtocolFrames) {
  arm();
  EXPECT_TRUE(backend_->take_wire_log().empty());  // not recording by default
  backend_->record_wire(true);
  run({30.0, 40.0, -20.0}, 1);
  bool odrive_input_pos = false, cia402_sync = false, hid_report = false, maestro_target = false,
       mit_command = false;
  for (const sim::WireRecord& record : backend_->take_wire_log()) {
    if (record.kind == sim::WireRecord::Kind::can && record.transport == "can_odrive")
      odrive_input_pos |=
          record.can.id == codec::odrive::arbitration_id(5, codec::odrive::Command::set_input_pos);
    if (record.kind == sim::WireRecord::Kind::can && record.transport == "can_mit")
      mit_command |= record.can.id == 7 && record.can.length == 8;
    if (record.kind == sim::WireRecord::Kind::can && record.transport == "can_open")
      cia402_sync |= record.can.id == 0x080 && record.can.length == 0;
    hid_report |= record.kind == sim::WireRecord::Kind::hid_report &&
                  record.hid_report.size() == 9 && record.hid_report[0] == 3;
    maestro_target |= record.kind == sim::WireRecord::Kind::usb_control &&
                      record.usb.request == 0x85 && record.usb.index == 4;
  }
  EXPECT_TRUE(odrive_input_pos);
  EXPECT_TRUE(mit_command);
  EXPECT_TRUE(cia402_sync);
  EXPECT_TRUE(hid_report);
  EXPECT_TRUE(maestro_target);
}

TEST_F(SimLoop, EstopStopsDevicesAndReportsDeviceErrors) {
  arm();
  run({30.0, 40.0, -20.0}, 100);
  envelope_->estop();
  run({-30.0, -40.0, 20.0}, 5);
  for (std::size_t i = 0; i < rig_.actuators.size(); ++i) {
    if (rig_.actuators[i].protocol == Protocol::hid) continue;  // no stop command: frozen
    SCOPED_TRACE(rig_.actuators[i].name);
    if (rig_.actuators[i].protocol == Protocol::cia402) {
      EXPECT_FALSE(feedback_for(i)->enabled);  // quick stop active
    } else {
      EXPECT_FALSE(backend_->device_enabled(i));
    }
  }
  // The ODrive heartbeat now carries ESTOP_REQUESTED.
  EXPECT_NE(feedback_for(0)->device_error, 0u);
  bool odrive_fault = false;
  for (const BackendFault& fault : backend_->poll_faults()) odrive_fault |= fault.actuator == 0;
  EXPECT_TRUE(odrive_fault);
  // Positions stay put after the stop: poses after the e-stop moved nothing.
  const double held = backend_->servo(4).output_position();
  run({-30.0, -40.0, 20.0}, 50);
  EXPECT_DOUBLE_EQ(backend_->servo(4).output_position(), held);
}

TEST_F(SimLoop, DisarmSwitchesDrivesOff) {
  arm();
  run({10.0, 10.0, 10.0}, 50);
  envelope_->disarm();
  run({10.0, 10.0, 10.0}, 2);
  EXPECT_FALSE(backend_->device_enabled(0));  // ODrive idle
  EXPECT_FALSE(backend_->device_enabled(1));  // MIT exit motor mode
  EXPECT_FALSE(backend_->device_enabled(4));  // Maestro target 0
  EXPECT_FALSE(feedback_for(2)->enabled);     // CiA 402 ready to switch on
}

// The shipped example rigs run end-to-end on the sim backend (it speaks their protocols).
TEST(SimBackend, ShippedExampleRigsTrackAPose) {
  const std::filesystem::path dir = MOCAP_RIG_CONFIG_DIR;
  for (const char* name : {"sim.toml", "odrive-can.toml", "mit-can.toml", "canopen-cia402.toml",
                           "hid-servo-board.toml", "maestro-usb.toml"}) {
    SCOPED_TRACE(name);
    const RigConfig rig = load_rig_file(dir / name);
    std::vector<std::string> layout;
    for (const ActuatorConfig& actuator : rig.actuators)
      for (const SourceTerm& term : actuator.source) layout.push_back(term.channel);
    std::sort(layout.begin(), layout.end());
    layout.erase(std::unique(layout.begin(), layout.end()), layout.end());
    const ChannelMapping mapping(rig, layout);
    sim::SimBackend backend(rig);
    SafetyEnvelope envelope(rig);
    backend.open();
    backend.arm();
    backend.advance(0.001);
    ASSERT_TRUE(envelope.arm(reported_positions(backend.read_feedback(), rig.actuators.size())));
    const std::vector<double> channels(layout.size(), 5.0);  // 5 degrees on every channel
    const double dt = 1.0 / rig.update_rate_hz;
    for (int i = 0; i < static_cast<int>(5.0 * rig.update_rate_hz); ++i) {
      envelope.submit_pose(mapping.combine(channels));
      apply(envelope.tick(dt), backend);
      backend.advance(dt);
      backend.read_feedback();
    }
    EXPECT_EQ(envelope.state(), EnvelopeState::tracking);
    const std::vector<double> sources = mapping.combine(channels);
    for (std::size_t i = 0; i < rig.actuators.size(); ++i) {
      const ActuatorConfig& a = rig.actuators[i];
      const double expected =
          std::clamp(source_to_actuator(a, sources[i]), a.min_position, a.max_position);
      const double tolerance = std::max(a.deadband, 1e-3 * (a.max_position - a.min_position));
      EXPECT_NEAR(backend.servo(i).output_position(), expected, tolerance + a.sim.backlash)
          << a.name;
    }
    EXPECT_TRUE(backend.poll_faults().empty());
  }
}

TEST(SimBackend, RejectsMisuse) {
  RigConfig rig = parse_rig(test::all_protocols_rig_toml(), "all.toml");
  sim::SimBackend backend(rig);
  EXPECT_THROW(backend.arm(), std::logic_error);
  EXPECT_THROW(sim::SimBackend(rig, std::vector<double>{1.0}), std::invalid_argument);
  backend.open();
  EXPECT_THROW(backend.send_setpoints(std::vector<ActuatorSetpoint>(2)), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::rig
