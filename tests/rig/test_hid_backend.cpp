// The hid backend's contract on a host without the device: which rigs it accepts, and the
// errors that name the missing board. Driving a board (reports, input positions, unplug and
// replug) runs against the kernel's real hid/hidraw stack in the VM (tests/vm/scenarios/hid.sh).

#include <gtest/gtest.h>

#include <string>

#include "mocap/rig/hid/hid_backend.hpp"
#include "mocap/rig/rig_file.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig {
namespace {

RigConfig board_rig(const std::string& serial) {
  return parse_rig(R"(
[rig]
name = "board"
update_rate_hz = 50.0
watchdog_periods = 10
watchdog_action = "home"
[transports.board]
kind = "hid"
vendor_id = 0x16C0
product_id = 0x05DF
serial = ")" + serial +
                   R"("
report_id = 1
slots = 4
sample_type = "uint16"
[[actuators]]
name = "pan"
source = "head.ry"
transport = "board"
address = 2
protocol = "hid"
units = "counts"
min_position = 1000
max_position = 2000
max_velocity = 1000
max_acceleration = 8000
home_position = 1500
)");
}

TEST(HidBackend, RejectsActuatorsOfOtherProtocols) {
  const RigConfig all = parse_rig(test::all_protocols_rig_toml());
  try {
    hid::HidBackend backend(all);
    FAIL() << "accepted a rig with CAN and Maestro actuators";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("is not an hid actuator"), std::string::npos)
        << error.what();
  }
}

TEST(HidBackend, MissingBoardIsAnErrorNamingIt) {
  hid::HidBackend backend(board_rig("no-such-board-serial"));
  try {
    backend.open();
    FAIL() << "opened a board that is not there";
  } catch (const BackendError& error) {
    EXPECT_EQ(std::string(error.what()),
              "HID device 16c0:05df serial 'no-such-board-serial' (transport 'board'): not found");
  }
  EXPECT_FALSE(backend.connected());
}

TEST(HidBackend, PathThatIsNoHidrawNodeIsAnErrorNamingIt) {
  hid::HidOptions options;
  options.path_override = "/nonexistent/hidraw7";
  hid::HidBackend backend(board_rig(""), options);
  try {
    backend.open();
    FAIL() << "opened " << options.path_override;
  } catch (const BackendError& error) {
    EXPECT_NE(std::string(error.what()).find("cannot open /nonexistent/hidraw7"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("transport 'board'"), std::string::npos);
  }
}

TEST(HidBackend, UseBeforeOpenIsALogicError) {
  hid::HidBackend backend(board_rig(""));
  const ActuatorSetpoint setpoint{1500.0, 0.0};
  EXPECT_THROW(backend.send_setpoints(std::span(&setpoint, 1)), std::logic_error);
  EXPECT_THROW(backend.read_feedback(), std::logic_error);
  EXPECT_THROW(backend.arm(), std::logic_error);
  EXPECT_THROW(backend.service(std::chrono::milliseconds(0)), std::logic_error);
  EXPECT_NO_THROW(backend.disarm());
  EXPECT_TRUE(backend.poll_faults().empty());
}

}  // namespace
}  // namespace mocap::rig
