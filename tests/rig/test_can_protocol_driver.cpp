#include <gtest/gtest.h>

#include <filesystem>

#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/rig_file.hpp"

namespace mocap::rig {
namespace {

namespace odrive = codec::odrive;
namespace mit = codec::mit;

RigConfig rig_from_file(const char* name) {
  return load_rig_file(std::filesystem::path(MOCAP_RIG_CONFIG_DIR) / name);
}

TEST(CanProtocolDriver, OdriveArmClearsErrorsSetsPositionModeThenClosedLoop) {
  const RigConfig config = rig_from_file("odrive-can.toml");
  const ActuatorConfig& hip = config.actuators[0];
  const auto frames = can_driver::arm_frames(hip);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0], odrive::clear_errors(hip.address));
  EXPECT_EQ(odrive::command_of(frames[1].id), odrive::Command::set_controller_mode);
  EXPECT_EQ(odrive::decode_set_axis_state(frames[2]), odrive::AxisState::closed_loop_control);
}

TEST(CanProtocolDriver, StopsUseEachDevicesOwnCommand) {
  const RigConfig odrive_rig = rig_from_file("odrive-can.toml");
  const RigConfig mit_rig = rig_from_file("mit-can.toml");
  EXPECT_EQ(can_driver::estop_frames(odrive_rig.actuators[1]),
            std::vector<codec::CanFrame>{odrive::estop(2)});
  EXPECT_EQ(can_driver::disarm_frames(odrive_rig.actuators[1])[0],
            odrive::set_axis_state(2, odrive::AxisState::idle));
  EXPECT_EQ(mit::special_of(can_driver::estop_frames(mit_rig.actuators[0])[0]), mit::Special::exit);
  EXPECT_EQ(mit::special_of(can_driver::arm_frames(mit_rig.actuators[0])[0]), mit::Special::enter);
}

TEST(CanProtocolDriver, FeedbackDecodesOnlyTheActuatorsOwnFrames) {
  const RigConfig config = rig_from_file("odrive-can.toml");
  const ActuatorConfig& hip = config.actuators[0];  // node 1, degrees
  const auto estimate =
      can_driver::decode_feedback(config, hip, odrive::encoder_estimates(1, 0.25f, 0.0f));
  ASSERT_TRUE(estimate && estimate->position);
  EXPECT_NEAR(*estimate->position, 90.0, 1e-4);
  EXPECT_FALSE(can_driver::decode_feedback(config, hip, odrive::encoder_estimates(2, 0.25f, 0.0f)));
  // Our own request (RTR) is not feedback.
  EXPECT_FALSE(can_driver::decode_feedback(config, hip, odrive::request_encoder_estimates(1)));
  const auto beat = can_driver::decode_feedback(
      config, hip, odrive::heartbeat(1, 0x4000, odrive::AxisState::idle));
  ASSERT_TRUE(beat);
  EXPECT_EQ(beat->enabled, false);
  EXPECT_EQ(beat->device_error, 0x4000u);
}

TEST(CanProtocolDriver, MergeKeepsFieldsTheUpdateLacks) {
  ActuatorFeedback feedback;
  feedback.position = 3.0;
  can_driver::FeedbackUpdate update;
  update.enabled = true;
  can_driver::merge(feedback, update);
  EXPECT_EQ(feedback.position, 3.0);
  EXPECT_TRUE(feedback.enabled);
}

TEST(CanProtocolDriver, RefusesProtocolsItDoesNotSpeak) {
  const RigConfig config = rig_from_file("canopen-cia402.toml");
  EXPECT_FALSE(can_driver::speaks(config.actuators[0].protocol));
  EXPECT_THROW(can_driver::arm_frames(config.actuators[0]), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::rig
