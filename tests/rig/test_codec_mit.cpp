#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/codec/mit_can.hpp"

namespace mocap::rig::codec {
namespace {

using Bytes = std::vector<std::uint8_t>;
std::vector<std::uint8_t> bytes(const CanFrame& frame) {
  return {frame.payload().begin(), frame.payload().end()};
}

MitModel mini_cheetah() {
  return MitModel{"mini-cheetah", -12.5, 12.5, -65, 65, 0, 500, 0, 5, -18, 18};
}

TEST(MitCodec, ZeroCommandGoldenBytes) {
  // Mid-range codes: p 0x7FFF, v 0x7FF, kp 0, kd 0, t 0x7FF.
  CanFrame frame = mit::encode_command(1, {}, mini_cheetah());
  EXPECT_EQ(frame.id, 1u);
  EXPECT_EQ(bytes(frame), (Bytes{0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF}));
}

TEST(MitCodec, ExtremesGoldenBytesAndHostSideClamping) {
  const Bytes expected{0xFF, 0xFF, 0x00, 0x0F, 0xFF, 0xFF, 0xF0, 0x00};
  EXPECT_EQ(bytes(mit::encode_command(2, {12.5, -65.0, 500.0, 5.0, -18.0}, mini_cheetah())),
            expected);
  // Out-of-range values clamp to the same codes instead of wrapping.
  EXPECT_EQ(bytes(mit::encode_command(2, {1e9, -1e9, 1e9, 1e9, -1e9}, mini_cheetah())), expected);
}

TEST(MitCodec, FieldPackingIsBigEndianNibbleShared) {
  // p=0x1234, v=0xABC, kp=0x123, kd=0x456, t=0x789 built from exact code values.
  const MitModel model = mini_cheetah();
  mit::Command command;
  command.position_rad = mit::dequantize(0x1234, -12.5, 12.5, 16) + 1e-9;
  command.velocity_rad_s = mit::dequantize(0xABC, -65, 65, 12) + 1e-9;
  command.kp = mit::dequantize(0x123, 0, 500, 12) + 1e-9;
  command.kd = mit::dequantize(0x456, 0, 5, 12) + 1e-9;
  command.torque_ff = mit::dequantize(0x789, -18, 18, 12) + 1e-9;
  CanFrame frame = mit::encode_command(3, command, model);
  EXPECT_EQ(bytes(frame), (Bytes{0x12, 0x34, 0xAB, 0xC1, 0x23, 0x45, 0x67, 0x89}));
  auto decoded = mit::decode_command(frame, model);
  ASSERT_TRUE(decoded);
  EXPECT_NEAR(decoded->position_rad, command.position_rad, 1e-6);
  EXPECT_NEAR(decoded->kd, command.kd, 1e-6);
}

TEST(MitCodec, SpecialCommands) {
  EXPECT_EQ(bytes(mit::enter_motor_mode(5)),
            (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC}));
  EXPECT_EQ(bytes(mit::exit_motor_mode(5)),
            (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFD}));
  EXPECT_EQ(bytes(mit::zero_position(5)), (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFE}));
  EXPECT_EQ(mit::enter_motor_mode(5).id, 5u);
  EXPECT_EQ(mit::special_of(mit::enter_motor_mode(5)), mit::Special::enter);
  EXPECT_EQ(mit::special_of(mit::exit_motor_mode(5)), mit::Special::exit);
  EXPECT_EQ(mit::special_of(mit::zero_position(5)), mit::Special::zero);
  EXPECT_EQ(mit::special_of(mit::encode_command(5, {}, mini_cheetah())), mit::Special::none);
  EXPECT_FALSE(mit::decode_command(mit::enter_motor_mode(5), mini_cheetah()));
}

TEST(MitCodec, DecodesReply) {
  CanFrame frame;
  frame.id = 0;
  frame.length = 6;
  frame.data = {0x01, 0x7F, 0xFF, 0x7F, 0xF7, 0xFF};
  auto reply = mit::decode_reply(frame, mini_cheetah());
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->motor_id, 1);
  EXPECT_NEAR(reply->position_rad, 0.0, 25.0 / 65535);
  EXPECT_NEAR(reply->velocity_rad_s, 0.0, 130.0 / 4095);
  EXPECT_NEAR(reply->torque, 0.0, 36.0 / 4095);
  EXPECT_EQ(mit::encode_reply(0, {1, 0.0, 0.0, 0.0}, mini_cheetah()), frame);

  CanFrame max_reply = mit::encode_reply(0, {9, 12.5, 65.0, -18.0}, mini_cheetah());
  EXPECT_EQ(bytes(max_reply), (Bytes{0x09, 0xFF, 0xFF, 0xFF, 0xF0, 0x00}));
  frame.length = 5;
  EXPECT_FALSE(mit::decode_reply(frame, mini_cheetah()));
}

TEST(MitCodec, QuantizeNeverExceedsValue) {
  for (double x = -12.5; x <= 12.5; x += 0.0137) {
    const double back = mit::dequantize(mit::quantize(x, -12.5, 12.5, 16), -12.5, 12.5, 16);
    EXPECT_LE(back, x + 1e-12);
    EXPECT_GT(back, x - 25.0 / 65535 - 1e-12);
  }
}

}  // namespace
}  // namespace mocap::rig::codec
