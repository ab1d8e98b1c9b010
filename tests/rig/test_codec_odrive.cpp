#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/codec/odrive_can.hpp"

namespace mocap::rig::codec {
namespace {

std::vector<std::uint8_t> bytes(const CanFrame& frame) {
  return {frame.payload().begin(), frame.payload().end()};
}
using Bytes = std::vector<std::uint8_t>;

TEST(OdriveCodec, ArbitrationIdIsNodeShiftedFivePlusCommand) {
  EXPECT_EQ(odrive::arbitration_id(3, odrive::Command::set_input_pos), 0x06Cu);
  EXPECT_EQ(odrive::arbitration_id(63, odrive::Command::clear_errors), 0x7F8u);
  EXPECT_EQ(odrive::node_of(0x06C), 3);
  EXPECT_EQ(odrive::command_of(0x06C), odrive::Command::set_input_pos);
}

TEST(OdriveCodec, SetInputPosGoldenBytes) {
  // 1.5 turns = 0x3FC00000; vel_ff 2.0 -> 2000 = 0x07D0; torque_ff -0.5 -> -500 = 0xFE0C.
  CanFrame frame = odrive::set_input_pos(3, 1.5f, 2.0, -0.5);
  EXPECT_EQ(frame.id, 0x06Cu);
  EXPECT_FALSE(frame.remote);
  EXPECT_EQ(bytes(frame), (Bytes{0x00, 0x00, 0xC0, 0x3F, 0xD0, 0x07, 0x0C, 0xFE}));
  auto decoded = odrive::decode_set_input_pos(frame);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->node_id, 3);
  EXPECT_FLOAT_EQ(decoded->position_turns, 1.5f);
  EXPECT_DOUBLE_EQ(decoded->velocity_ff_turns_s, 2.0);
  EXPECT_DOUBLE_EQ(decoded->torque_ff_nm, -0.5);
}

TEST(OdriveCodec, FeedForwardIsClampedToInt16) {
  CanFrame frame = odrive::set_input_pos(1, -2.0f, 1000.0, -1000.0);
  EXPECT_EQ(bytes(frame), (Bytes{0x00, 0x00, 0x00, 0xC0, 0xFF, 0x7F, 0x00, 0x80}));
}

TEST(OdriveCodec, StateModeEstopClearErrorsGoldenBytes) {
  CanFrame state = odrive::set_axis_state(1, odrive::AxisState::closed_loop_control);
  EXPECT_EQ(state.id, 0x027u);
  EXPECT_EQ(bytes(state), (Bytes{0x08, 0x00, 0x00, 0x00}));
  EXPECT_EQ(odrive::decode_set_axis_state(state), odrive::AxisState::closed_loop_control);

  CanFrame mode =
      odrive::set_controller_mode(1, odrive::ControlMode::position, odrive::InputMode::passthrough);
  EXPECT_EQ(mode.id, 0x02Bu);
  EXPECT_EQ(bytes(mode), (Bytes{0x03, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00}));

  CanFrame stop = odrive::estop(2);
  EXPECT_EQ(stop.id, 0x042u);
  EXPECT_EQ(stop.length, 0);

  CanFrame clear = odrive::clear_errors(2);
  EXPECT_EQ(clear.id, 0x058u);
  EXPECT_EQ(bytes(clear), (Bytes{0x00}));

  CanFrame request = odrive::request_encoder_estimates(4);
  EXPECT_EQ(request.id, 0x089u);
  EXPECT_TRUE(request.remote);
}

TEST(OdriveCodec, DecodesHeartbeat) {
  CanFrame frame;
  frame.id = 0x021;
  frame.length = 8;
  frame.data = {0x01, 0x40, 0x00, 0x00, 0x08, 0x00, 0x01, 0x00};
  auto beat = odrive::decode_heartbeat(frame);
  ASSERT_TRUE(beat);
  EXPECT_EQ(beat->node_id, 1);
  EXPECT_EQ(beat->axis_error, 0x4001u);
  EXPECT_EQ(beat->axis_state, odrive::AxisState::closed_loop_control);
  EXPECT_TRUE(beat->trajectory_done);
  EXPECT_EQ(odrive::heartbeat(1, 0x4001, odrive::AxisState::closed_loop_control, 0, true), frame);

  frame.id = 0x029;  // not a heartbeat
  EXPECT_FALSE(odrive::decode_heartbeat(frame));
  frame.id = 0x021;
  frame.length = 3;  // too short
  EXPECT_FALSE(odrive::decode_heartbeat(frame));
}

TEST(OdriveCodec, DecodesEncoderEstimates) {
  CanFrame frame;
  frame.id = 0x029;
  frame.length = 8;
  frame.data = {0x00, 0x00, 0x80, 0x3E, 0x00, 0x00, 0x80, 0xBF};  // 0.25, -1.0
  auto estimate = odrive::decode_encoder_estimates(frame);
  ASSERT_TRUE(estimate);
  EXPECT_EQ(estimate->node_id, 1);
  EXPECT_FLOAT_EQ(estimate->position_turns, 0.25f);
  EXPECT_FLOAT_EQ(estimate->velocity_turns_s, -1.0f);
  EXPECT_EQ(odrive::encoder_estimates(1, 0.25f, -1.0f), frame);
  frame.remote = true;  // a request, not an answer
  EXPECT_FALSE(odrive::decode_encoder_estimates(frame));
}

}  // namespace
}  // namespace mocap::rig::codec
