#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/codec/hid_report.hpp"
#include "mocap/rig/codec/maestro_usb.hpp"

namespace mocap::rig::codec {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(HidCodec, Int16LittleEndianReportIdFirst) {
  HidReportLayout layout{2, 3, SampleType::int16, ByteOrder::little};
  const std::vector<std::int32_t> values{1, -2, 300};
  Bytes report = hid::encode_report(layout, values);
  EXPECT_EQ(report, (Bytes{0x02, 0x01, 0x00, 0xFE, 0xFF, 0x2C, 0x01}));
  EXPECT_EQ(hid::decode_report(layout, report), values);
}

TEST(HidCodec, Uint16BigEndianAndClamping) {
  HidReportLayout layout{7, 3, SampleType::uint16, ByteOrder::big};
  Bytes report = hid::encode_report(layout, std::vector<std::int32_t>{1, 70000, -5});
  EXPECT_EQ(report, (Bytes{0x07, 0x00, 0x01, 0xFF, 0xFF, 0x00, 0x00}));
  HidReportLayout signed_layout{7, 1, SampleType::int16, ByteOrder::big};
  EXPECT_EQ(hid::encode_report(signed_layout, std::vector<std::int32_t>{40000}),
            (Bytes{0x07, 0x7F, 0xFF}));
}

TEST(HidCodec, RejectsMismatchedReports) {
  HidReportLayout layout{2, 2, SampleType::int16, ByteOrder::little};
  EXPECT_THROW(hid::encode_report(layout, std::vector<std::int32_t>{1}), std::invalid_argument);
  EXPECT_THROW(hid::decode_report(layout, Bytes{0x02, 0x00}), std::invalid_argument);
  EXPECT_THROW(hid::decode_report(layout, Bytes{0x03, 0, 0, 0, 0}), std::invalid_argument);
}

TEST(MaestroCodec, ProductIds) {
  EXPECT_EQ(kMaestroVendorId, 0x1FFB);
  EXPECT_EQ(maestro_channel_count(0x0089), 6);
  EXPECT_EQ(maestro_channel_count(0x008A), 12);
  EXPECT_EQ(maestro_channel_count(0x008B), 18);
  EXPECT_EQ(maestro_channel_count(0x008C), 24);
  EXPECT_EQ(maestro_channel_count(0x0088), 0);
}

TEST(MaestroCodec, ControlTransfers) {
  using maestro::ControlTransfer;
  EXPECT_EQ(maestro::set_target(3, 6000), (ControlTransfer{0x40, 0x85, 6000, 3, 0}));
  EXPECT_EQ(maestro::set_target_us(3, 1500.0), (ControlTransfer{0x40, 0x85, 6000, 3, 0}));
  EXPECT_EQ(maestro::set_target_us(0, 1500.1), (ControlTransfer{0x40, 0x85, 6000, 0, 0}));
  EXPECT_EQ(maestro::set_target_us(0, 1500.2), (ControlTransfer{0x40, 0x85, 6001, 0, 0}));
  EXPECT_EQ(maestro::set_speed(2, 10), (ControlTransfer{0x40, 0x84, 10, 2, 0}));
  EXPECT_EQ(maestro::set_acceleration(2, 5), (ControlTransfer{0x40, 0x84, 5, 0x82, 0}));
  EXPECT_EQ(maestro::clear_errors(), (ControlTransfer{0x40, 0x86, 0, 0, 0}));
}

TEST(MaestroCodec, StateReadsAndDecoding) {
  maestro::StateRead micro = maestro::get_state(kMicroMaestro6);
  EXPECT_EQ(micro.transfer, (maestro::ControlTransfer{0xC0, 0x83, 0, 0, 140}));
  EXPECT_EQ(micro.servo_status_offset, 98u);
  maestro::StateRead mini = maestro::get_state(kMiniMaestro12);
  EXPECT_EQ(mini.transfer, (maestro::ControlTransfer{0xC0, 0x87, 0, 0, 84}));
  EXPECT_THROW(maestro::get_state(0x1234), std::invalid_argument);

  Bytes reply(140, 0);
  // Channel 1: position 6000 (0x1770), target 6400 (0x1900), speed 20, acceleration 3.
  const std::size_t at = 98 + 7;
  reply[at + 0] = 0x70;
  reply[at + 1] = 0x17;
  reply[at + 2] = 0x00;
  reply[at + 3] = 0x19;
  reply[at + 4] = 20;
  reply[at + 6] = 3;
  auto servos = maestro::decode_state(micro, reply);
  ASSERT_EQ(servos.size(), 6u);
  EXPECT_EQ(servos[1], (maestro::ServoStatus{6000, 6400, 20, 3}));
  EXPECT_EQ(servos[0], (maestro::ServoStatus{}));
  EXPECT_EQ(maestro::encode_state(micro, servos), reply);
  EXPECT_THROW(maestro::decode_state(micro, Bytes(100, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::rig::codec
