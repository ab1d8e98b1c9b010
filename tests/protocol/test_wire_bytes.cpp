// Exact bytes written out by hand from SPEC.md, independent of the encoder and the vectors.
#include <gtest/gtest.h>

#include "message_json.hpp"
#include "protocol_test_helpers.hpp"

namespace mocap::protocol {
namespace {

TEST(ProtocolWireBytes, HelloMatchesSpec) {
  // magic "MCAP", payload_size 18, type 0x0001, flags 0, request id 1;
  // version_count 1, versions [1], client_name "mocap-py/0.1".
  // clang-format off
  const std::string expected =
      "4d434150" "12000000" "0100" "0000" "01000000"
      "0100" "0100" "0c00" "6d6f6361702d70792f302e31";
  // clang-format on
  EXPECT_EQ(to_hex(test::encoded(Message{1, Hello{{1}, "mocap-py/0.1"}})), expected);
}

TEST(ProtocolWireBytes, TimeReplyMatchesSpec) {
  // payload_size 24, type 0x0041, request id 8; t0 = 5e9, t1 = 7000100000, t2 = 7000150000.
  // clang-format off
  const std::string expected =
      "4d434150" "18000000" "4100" "0000" "08000000"
      "00f2052a01000000" "a00c3da101000000" "f0cf3da101000000";
  // clang-format on
  EXPECT_EQ(
      to_hex(test::encoded(Message{8, TimeReply{5'000'000'000, 7'000'100'000, 7'000'150'000}})),
      expected);
}

TEST(ProtocolWireBytes, PoseMatchesSpec) {
  Pose pose;
  pose.subscription_id = 1;
  pose.sequence = 2;
  pose.server_time_ns = 3;
  pose.clip_time = 0.5;
  pose.dropped_frames = 4;
  pose.layout = PoseLayout{PoseKind::world_tips, false, {7}, {3}};
  pose.values = {1.0, -2.0, 0.25};
  // clang-format off
  const std::string expected =
      "4d434150" "43000000" "3200" "0000" "05000000"  // 67-byte payload, type 0x0032
      "01000000" "0200000000000000" "0300000000000000" "000000000000e03f" "04000000"
      "03" "00" "0100" "0700" "03"                    // world_tips, no velocities, bone 7: 3
      "03000000"                                      // value_count
      "000000000000f03f" "00000000000000c0" "000000000000d03f";
  // clang-format on
  EXPECT_EQ(to_hex(test::encoded(Message{5, pose})), expected);
}

}  // namespace
}  // namespace mocap::protocol
