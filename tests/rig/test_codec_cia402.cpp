#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/codec/cia402.hpp"

namespace mocap::rig::codec {
namespace {

using Bytes = std::vector<std::uint8_t>;
std::vector<std::uint8_t> bytes(const CanFrame& frame) {
  return {frame.payload().begin(), frame.payload().end()};
}
using cia402::DriveState;

TEST(Cia402Codec, NmtSyncAndSdoGoldenBytes) {
  CanFrame start = cia402::nmt(cia402::NmtCommand::start, 5);
  EXPECT_EQ(start.id, 0x000u);
  EXPECT_EQ(bytes(start), (Bytes{0x01, 0x05}));
  EXPECT_EQ(bytes(cia402::nmt(cia402::NmtCommand::reset_node, 0)), (Bytes{0x81, 0x00}));

  CanFrame sync = cia402::sync(Cia402Settings{});
  EXPECT_EQ(sync.id, 0x080u);
  EXPECT_EQ(sync.length, 0);

  // Modes of operation 0x6060 := 8 (cyclic synchronous position), one byte.
  CanFrame mode = cia402::sdo_download(5, cia402::kModesOfOperation, 0, 8, 1);
  EXPECT_EQ(mode.id, 0x605u);
  EXPECT_EQ(bytes(mode), (Bytes{0x2F, 0x60, 0x60, 0x00, 0x08, 0x00, 0x00, 0x00}));
  CanFrame four = cia402::sdo_download(1, 0x607A, 0, 0x11223344, 4);
  EXPECT_EQ(bytes(four), (Bytes{0x23, 0x7A, 0x60, 0x00, 0x44, 0x33, 0x22, 0x11}));
  EXPECT_THROW(cia402::sdo_download(1, 0x6060, 0, 0, 3), std::invalid_argument);
}

TEST(Cia402Codec, RpdoControlwordAndTargetPositionLittleEndian) {
  Cia402Settings settings;
  CanFrame frame = cia402::encode_rpdo(settings, {5, 0x000F, 100000});
  EXPECT_EQ(frame.id, 0x205u);
  EXPECT_EQ(bytes(frame), (Bytes{0x0F, 0x00, 0xA0, 0x86, 0x01, 0x00}));
  CanFrame negative = cia402::encode_rpdo(settings, {5, 0x0002, -2});
  EXPECT_EQ(bytes(negative), (Bytes{0x02, 0x00, 0xFE, 0xFF, 0xFF, 0xFF}));
  auto decoded = cia402::decode_rpdo(settings, negative);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->node_id, 5);
  EXPECT_EQ(decoded->controlword, 0x0002);
  EXPECT_EQ(decoded->target_position, -2);
}

TEST(Cia402Codec, MappingFromRigFileIsHonoured) {
  // Position first, then controlword, on RPDO2 (0x300 + node).
  Cia402Settings settings;
  settings.rpdo_cob_id_base = 0x300;
  settings.rpdo_mapping = {{0x607A, 0, 32}, {0x6040, 0, 16}};
  CanFrame frame = cia402::encode_rpdo(settings, {2, 0x0006, 0x01020304});
  EXPECT_EQ(frame.id, 0x302u);
  EXPECT_EQ(bytes(frame), (Bytes{0x04, 0x03, 0x02, 0x01, 0x06, 0x00}));
}

TEST(Cia402Codec, DecodesTpdo) {
  CanFrame frame;
  frame.id = 0x185;
  frame.length = 6;
  frame.data = {0x37, 0x02, 0xFF, 0xFF, 0xFF, 0xFF};
  auto tpdo = cia402::decode_tpdo(Cia402Settings{}, frame);
  ASSERT_TRUE(tpdo);
  EXPECT_EQ(tpdo->node_id, 5);
  EXPECT_EQ(tpdo->statusword, 0x0237);
  EXPECT_EQ(tpdo->position_actual, -1);
  EXPECT_EQ(cia402::drive_state(tpdo->statusword), DriveState::operation_enabled);
  EXPECT_EQ(cia402::encode_tpdo(Cia402Settings{}, *tpdo), frame);
  frame.length = 4;
  EXPECT_FALSE(cia402::decode_tpdo(Cia402Settings{}, frame));
  frame.length = 6;
  frame.id = 0x285;
  EXPECT_FALSE(cia402::decode_tpdo(Cia402Settings{}, frame));
}

TEST(Cia402Codec, StatuswordDecoding) {
  EXPECT_EQ(cia402::drive_state(0x0000), DriveState::not_ready_to_switch_on);
  EXPECT_EQ(cia402::drive_state(0x0250), DriveState::switch_on_disabled);
  EXPECT_EQ(cia402::drive_state(0x0231), DriveState::ready_to_switch_on);
  EXPECT_EQ(cia402::drive_state(0x0233), DriveState::switched_on);
  EXPECT_EQ(cia402::drive_state(0x1637), DriveState::operation_enabled);
  EXPECT_EQ(cia402::drive_state(0x0217), DriveState::quick_stop_active);
  EXPECT_EQ(cia402::drive_state(0x021F), DriveState::fault_reaction_active);
  EXPECT_EQ(cia402::drive_state(0x0218), DriveState::fault);
  for (DriveState state :
       {DriveState::switch_on_disabled, DriveState::ready_to_switch_on, DriveState::switched_on,
        DriveState::operation_enabled, DriveState::quick_stop_active, DriveState::fault})
    EXPECT_EQ(cia402::drive_state(cia402::statusword_for(state)), state)
        << cia402::to_string(state);
}

TEST(Cia402Codec, PowerStateMachineEnablesInOrder) {
  cia402::PowerStateMachine machine;
  machine.set_goal(cia402::PowerStateMachine::Goal::operation_enabled);
  EXPECT_EQ(machine.next_controlword(0x0250), 0x06);  // switch on disabled -> shutdown
  EXPECT_EQ(machine.next_controlword(0x0231), 0x07);  // ready -> switch on
  EXPECT_EQ(machine.next_controlword(0x0233), 0x0F);  // switched on -> enable operation
  EXPECT_EQ(machine.next_controlword(0x0237), 0x0F);  // stay enabled
  EXPECT_TRUE(machine.reached(0x0237));
  EXPECT_FALSE(machine.reached(0x0233));
  EXPECT_EQ(machine.next_controlword(0x0000), 0x00);  // not ready: wait
}

TEST(Cia402Codec, PowerStateMachineFaultResetUsesRisingEdge) {
  cia402::PowerStateMachine machine;
  machine.set_goal(cia402::PowerStateMachine::Goal::operation_enabled);
  EXPECT_EQ(machine.next_controlword(0x0218), 0x80);
  EXPECT_EQ(machine.next_controlword(0x0218), 0x00);  // drop bit 7 so the next is an edge
  EXPECT_EQ(machine.next_controlword(0x0218), 0x80);
  EXPECT_EQ(machine.next_controlword(0x0250), 0x06);
}

TEST(Cia402Codec, PowerStateMachineQuickStopAndDisable) {
  cia402::PowerStateMachine machine;
  machine.set_goal(cia402::PowerStateMachine::Goal::quick_stop);
  EXPECT_EQ(machine.next_controlword(0x0237), 0x02);
  EXPECT_TRUE(machine.reached(0x0217));
  machine.set_goal(cia402::PowerStateMachine::Goal::disabled);
  EXPECT_EQ(machine.next_controlword(0x0237), 0x06);
  EXPECT_TRUE(machine.reached(0x0231));
}

}  // namespace
}  // namespace mocap::rig::codec
