// The SocketCAN backend's CiA 402 master against the simulated drive (sim::Cia402Drive):
// golden bytes of NMT start and of each cycle while the power state machine walks
// 0x06 -> 0x07 -> 0x0F, setpoints only once enabled, quick stop for e-stop.

#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/sim/cia402_drive.hpp"
#include "mocap/rig/socketcan/cia402_master.hpp"

namespace mocap::rig {
namespace {

using Bytes = std::vector<std::uint8_t>;
Bytes bytes(const codec::CanFrame& frame) {
  return {frame.payload().begin(), frame.payload().end()};
}

RigConfig one_drive() {
  RigConfig config;
  config.name = "cia402-test";
  config.update_rate_hz = 250.0;
  config.watchdog_periods = 25;
  TransportConfig can;
  can.name = "can2";
  can.kind = TransportKind::socketcan;
  can.interface = "vcan0";
  config.transports["can2"] = can;
  ActuatorConfig a;
  a.name = "hip_yaw";
  a.source = {{"lfemur.rz", 1.0}};
  a.transport = "can2";
  a.address = 3;
  a.protocol = Protocol::cia402;
  a.units = Units::counts;
  a.min_position = -40000;
  a.max_position = 40000;
  a.max_velocity = 200000;
  a.max_acceleration = 2000000;
  a.home_position = 0;
  config.actuators.push_back(a);
  return config;
}

// Sends one cycle to the drive; returns the cycle and feeds the drive's TPDO back.
struct Loop {
  RigConfig config = one_drive();
  const std::size_t members[1] = {0};
  socketcan::Cia402Master master{config, config.transports.at("can2"), members};
  sim::Cia402Drive drive{config.actuators[0], config.transports.at("can2").cia402};
  sim::ServoModel servo{sim::ServoParams{0.01, 400000, 4000000, 0}, 1234.0};
  std::vector<ActuatorFeedback> feedback = std::vector<ActuatorFeedback>(1);

  std::vector<codec::CanFrame> run(std::span<const ActuatorSetpoint> setpoints = {}) {
    std::vector<codec::CanFrame> frames = master.cycle(setpoints);
    for (const codec::CanFrame& frame : frames)
      if (drive.receive(frame))
        if (auto tpdo = drive.on_sync(servo)) master.receive(*tpdo, feedback);
    return frames;
  }
};

TEST(SocketCanCia402, NmtStartThenEnablingCyclesGoldenBytes) {
  Loop loop;
  const auto start = loop.master.start_frames();
  ASSERT_EQ(start.size(), 1u);
  EXPECT_EQ(start[0].id, 0x000u);
  EXPECT_EQ(bytes(start[0]), (Bytes{0x01, 0x03}));
  loop.drive.receive(start[0]);
  ASSERT_TRUE(loop.drive.operational());

  loop.master.set_goal(socketcan::Cia402Master::Goal::operation_enabled);
  // Cycle 1: statusword unknown (0) -> controlword 0x00; hold at home 0. RPDO 0x203, SYNC 0x080.
  auto cycle = loop.run();
  ASSERT_EQ(cycle.size(), 2u);
  EXPECT_EQ(cycle[0].id, 0x203u);
  EXPECT_EQ(bytes(cycle[0]), (Bytes{0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(cycle[1].id, 0x080u);
  EXPECT_EQ(cycle[1].length, 0);
  ASSERT_TRUE(loop.feedback[0].position);
  EXPECT_EQ(*loop.feedback[0].position, 1234.0);  // TPDO position actual
  // Switch on disabled -> 0x06 (hold at the actual 1234 = 0x04D2), -> 0x07, -> 0x0F.
  EXPECT_EQ(bytes(loop.run()[0]), (Bytes{0x06, 0x00, 0xD2, 0x04, 0x00, 0x00}));
  EXPECT_EQ(loop.drive.state(), codec::cia402::DriveState::ready_to_switch_on);
  EXPECT_EQ(bytes(loop.run()[0]), (Bytes{0x07, 0x00, 0xD2, 0x04, 0x00, 0x00}));
  EXPECT_EQ(loop.drive.state(), codec::cia402::DriveState::switched_on);
  EXPECT_FALSE(loop.feedback[0].enabled);
  // Not enabled yet: a setpoint is not passed on, the cycle holds.
  const ActuatorSetpoint far[1] = {{30000.0, 0.0}};
  EXPECT_EQ(bytes(loop.run(far)[0]), (Bytes{0x0F, 0x00, 0xD2, 0x04, 0x00, 0x00}));
  EXPECT_EQ(loop.drive.state(), codec::cia402::DriveState::operation_enabled);
  EXPECT_TRUE(loop.feedback[0].enabled);
  // Enabled: the target is the setpoint (2000 = 0x07D0), clamped inside the limits.
  const ActuatorSetpoint near[1] = {{2000.2, 0.0}};
  EXPECT_EQ(bytes(loop.run(near)[0]), (Bytes{0x0F, 0x00, 0xD0, 0x07, 0x00, 0x00}));
  EXPECT_EQ(loop.servo.target(), 2000.0);
  const ActuatorSetpoint beyond[1] = {{1e9, 0.0}};
  EXPECT_EQ(bytes(loop.run(beyond)[0]), (Bytes{0x0F, 0x00, 0x40, 0x9C, 0x00, 0x00}));  // 40000
}

TEST(SocketCanCia402, QuickStopAndDisable) {
  Loop loop;
  loop.drive.receive(loop.master.start_frames()[0]);
  loop.master.set_goal(socketcan::Cia402Master::Goal::operation_enabled);
  for (int i = 0; i < 6 && !loop.feedback[0].enabled; ++i) loop.run();
  ASSERT_TRUE(loop.feedback[0].enabled);
  loop.master.set_goal(socketcan::Cia402Master::Goal::quick_stop);
  const auto cycle = loop.run();
  EXPECT_EQ(cycle[0].data[0], 0x02);  // controlword quick stop
  EXPECT_EQ(loop.drive.state(), codec::cia402::DriveState::quick_stop_active);
  EXPECT_FALSE(loop.feedback[0].enabled);
  loop.master.set_goal(socketcan::Cia402Master::Goal::disabled);
  loop.run();  // quick stop active -> 0x06 keeps it there until voltage is removed
  loop.master.set_goal(socketcan::Cia402Master::Goal::operation_enabled);
  for (int i = 0; i < 8 && !loop.feedback[0].enabled; ++i) loop.run();
  EXPECT_TRUE(loop.feedback[0].enabled) << "re-enabling after a quick stop";
}

}  // namespace
}  // namespace mocap::rig
