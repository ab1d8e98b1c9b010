#ifdef MOCAP_RIG_HAS_SOCKETCAN

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/socketcan/can_socket.hpp"
#include "mocap/rig/socketcan/socketcan_backend.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig::socketcan {
namespace {

std::string message_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::exception& error) {
    return error.what();
  }
  return "";
}

TEST(CanSocket, MissingInterfaceIsNamedInTheError) {
  const std::string message = message_of([] { CanSocket socket("nosuchcan7"); });
  EXPECT_EQ(message.rfind("CAN interface 'nosuchcan7': no such interface", 0), 0u) << message;
}

TEST(CanSocket, OverlongInterfaceNameIsRejected) {
  const std::string message = message_of([] { CanSocket socket("an-interface-name-too-long"); });
  EXPECT_NE(message.find("invalid interface name"), std::string::npos) << message;
}

TEST(CanSocket, LoopbackIsNotACanInterface) {
  const std::string message = message_of([] { CanSocket socket("lo"); });
  if (message.find("no SocketCAN CAN_RAW support") != std::string::npos)
    GTEST_SKIP() << "this kernel has no CAN_RAW (" << message << "); the VM tests cover it";
  EXPECT_EQ(message.rfind("CAN interface 'lo': not a CAN interface", 0), 0u) << message;
}

RigConfig rig_from_file(const char* name) {
  return load_rig_file(std::filesystem::path(MOCAP_RIG_CONFIG_DIR) / name);
}

TEST(SocketCanBackend, AcceptsOdriveAndMitRigs) {
  EXPECT_NO_THROW(SocketCanBackend(rig_from_file("odrive-can.toml")));
  EXPECT_NO_THROW(SocketCanBackend(rig_from_file("mit-can.toml")));
}

TEST(SocketCanBackend, RejectsActuatorsItCannotDrive) {
  // CiA 402 is driven (cyclic synchronous position); HID boards are not on CAN.
  EXPECT_NO_THROW(SocketCanBackend(rig_from_file("canopen-cia402.toml")));
  const std::string hid =
      message_of([] { SocketCanBackend(rig_from_file("hid-servo-board.toml")); });
  EXPECT_NE(hid.find("not socketcan"), std::string::npos) << hid;
}

TEST(SocketCanBackend, OpenNamesTheMissingInterface) {
  RigConfig config = rig_from_file("odrive-can.toml");
  config.transports.begin()->second.interface = "nosuchcan8";
  SocketCanBackend backend(config);
  const std::string message = message_of([&] { backend.open(); });
  EXPECT_NE(message.find("CAN interface 'nosuchcan8'"), std::string::npos) << message;
}

TEST(SocketCanBackend, CommandsBeforeOpenAreRefused) {
  SocketCanBackend backend(rig_from_file("odrive-can.toml"));
  EXPECT_THROW(backend.arm(), std::logic_error);
  EXPECT_THROW(backend.estop(), std::logic_error);
  EXPECT_THROW(backend.read_feedback(), std::logic_error);
}

}  // namespace
}  // namespace mocap::rig::socketcan

#endif  // MOCAP_RIG_HAS_SOCKETCAN
