#ifdef MOCAP_RIG_HAS_SOCKETCAN

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>

#include "mocap/rig/socketcan/can_error.hpp"

namespace mocap::rig::socketcan {
namespace {

std::array<std::uint8_t, 8> controller_bits(std::uint8_t bits) {
  std::array<std::uint8_t, 8> data{};
  data[1] = bits;
  return data;
}

TEST(CanErrorFrame, BusOffIsFatal) {
  const CanErrorReport report = decode_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {});
  EXPECT_TRUE(report.bus_off);
  EXPECT_TRUE(report.fatal);
  EXPECT_EQ(report.description, "bus-off");
}

TEST(CanErrorFrame, RestartAndTxTimeoutAreFatal) {
  EXPECT_TRUE(decode_error_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {}).fatal);
  EXPECT_TRUE(decode_error_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {}).restarted);
  EXPECT_TRUE(decode_error_frame(CAN_ERR_FLAG | CAN_ERR_TX_TIMEOUT, {}).tx_timeout);
  EXPECT_TRUE(decode_error_frame(CAN_ERR_FLAG | CAN_ERR_TX_TIMEOUT, {}).fatal);
}

TEST(CanErrorFrame, ControllerWarningIsReportedButNotFatal) {
  const CanErrorReport report =
      decode_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, controller_bits(CAN_ERR_CRTL_TX_WARNING));
  EXPECT_TRUE(report.controller_problem);
  EXPECT_FALSE(report.fatal);
  EXPECT_EQ(report.description, "controller: TX error warning");
}

TEST(CanErrorFrame, ControllerPassiveAndOverflowAreFatal) {
  const CanErrorReport report =
      decode_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL,
                         controller_bits(CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_RX_OVERFLOW));
  EXPECT_TRUE(report.fatal);
  EXPECT_EQ(report.description, "controller: RX buffer overflow; RX error-passive");
}

TEST(CanErrorFrame, CombinedClassesAreAllNamed) {
  const CanErrorReport report = decode_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL,
                                                   controller_bits(CAN_ERR_CRTL_TX_PASSIVE));
  EXPECT_TRUE(report.bus_off && report.controller_problem && report.fatal);
  EXPECT_EQ(report.description, "bus-off; controller: TX error-passive");
}

TEST(CanErrorFrame, UnsubscribedClassIsDescribedByItsBits) {
  const CanErrorReport report = decode_error_frame(CAN_ERR_FLAG | CAN_ERR_LOSTARB, {});
  EXPECT_FALSE(report.fatal);
  EXPECT_EQ(report.description, "error frame with class bits 0x2");
}

TEST(CanErrorFrame, FilterSubscribesToBusOffControllerRestartAndTimeout) {
  const std::uint32_t mask = subscribed_error_classes();
  EXPECT_NE(mask & CAN_ERR_BUSOFF, 0u);
  EXPECT_NE(mask & CAN_ERR_CRTL, 0u);
  EXPECT_NE(mask & CAN_ERR_RESTARTED, 0u);
  EXPECT_NE(mask & CAN_ERR_TX_TIMEOUT, 0u);
  EXPECT_EQ(mask & CAN_ERR_LOSTARB, 0u);  // arbitration loss is normal bus life
}

}  // namespace
}  // namespace mocap::rig::socketcan

#endif  // MOCAP_RIG_HAS_SOCKETCAN
