#ifdef MOCAP_RIG_HAS_SOCKETCAN

#include <gtest/gtest.h>

#include <vector>

#include "mocap/rig/socketcan/tx_queue.hpp"

namespace mocap::rig::socketcan {
namespace {

codec::CanFrame frame(std::uint32_t id, std::uint8_t value) {
  codec::CanFrame result;
  result.id = id;
  result.length = 1;
  result.data[0] = value;
  return result;
}

// A kernel TX queue with room for `capacity` frames at a time.
struct FakeKernelQueue {
  std::size_t capacity;
  std::vector<codec::CanFrame> sent;
  SendStatus operator()(const codec::CanFrame& f) {
    if (sent.size() >= capacity) return SendStatus::queue_full;
    sent.push_back(f);
    return SendStatus::sent;
  }
};

TEST(TxQueue, SendsControlFramesFirstInOrderThenSetpoints) {
  TxQueue queue(2);
  queue.put_latest(0, frame(0x10, 1));
  queue.push_control(frame(0x01, 1));
  queue.push_control(frame(0x02, 2));
  FakeKernelQueue kernel{10, {}};
  EXPECT_EQ(queue.flush(std::ref(kernel)), 3u);
  ASSERT_EQ(kernel.sent.size(), 3u);
  EXPECT_EQ(kernel.sent[0].id, 0x01u);
  EXPECT_EQ(kernel.sent[1].id, 0x02u);
  EXPECT_EQ(kernel.sent[2].id, 0x10u);
  EXPECT_TRUE(queue.empty());
}

TEST(TxQueue, FullKernelQueueKeepsOnlyNewestSetpointPerActuator) {
  TxQueue queue(2);
  FakeKernelQueue kernel{0, {}};  // ENOBUFS on every send
  for (std::uint8_t tick = 0; tick < 5; ++tick) {
    queue.put_latest(0, frame(0x10, tick));
    queue.put_latest(1, frame(0x20, tick));
    EXPECT_EQ(queue.flush(std::ref(kernel)), 0u);
  }
  EXPECT_EQ(queue.pending_latest(), 2u);
  EXPECT_EQ(queue.superseded(), 8u);  // 4 stale setpoints per actuator never went out
  kernel.capacity = 10;               // the queue drains
  EXPECT_EQ(queue.flush(std::ref(kernel)), 2u);
  ASSERT_EQ(kernel.sent.size(), 2u);
  for (const codec::CanFrame& sent : kernel.sent) EXPECT_EQ(sent.data[0], 4) << "stale setpoint";
}

TEST(TxQueue, ControlFramesAreNeverDroppedWhenFull) {
  TxQueue queue(1);
  FakeKernelQueue kernel{0, {}};
  for (std::uint8_t i = 0; i < 4; ++i) queue.push_control(frame(0x02, i));
  EXPECT_EQ(queue.flush(std::ref(kernel)), 0u);
  EXPECT_EQ(queue.pending_control(), 4u);
  kernel.capacity = 2;
  EXPECT_EQ(queue.flush(std::ref(kernel)), 2u);
  EXPECT_EQ(queue.pending_control(), 2u);
  kernel.capacity = 10;
  queue.flush(std::ref(kernel));
  ASSERT_EQ(kernel.sent.size(), 4u);
  for (std::uint8_t i = 0; i < 4; ++i) EXPECT_EQ(kernel.sent[i].data[0], i);
}

TEST(TxQueue, DropLatestForgetsStaleMotionButKeepsControl) {
  TxQueue queue(2);
  queue.put_latest(0, frame(0x10, 1));
  queue.put_latest(1, frame(0x20, 1));
  queue.drop_latest();
  queue.push_control(frame(0x02, 0));
  FakeKernelQueue kernel{10, {}};
  queue.flush(std::ref(kernel));
  ASSERT_EQ(kernel.sent.size(), 1u);
  EXPECT_EQ(kernel.sent[0].id, 0x02u);
}

TEST(TxQueue, PartialFlushResumesAtTheStarvedSlot) {
  TxQueue queue(3);
  FakeKernelQueue kernel{1, {}};
  for (std::uint32_t slot = 0; slot < 3; ++slot) queue.put_latest(slot, frame(slot, 0));
  queue.flush(std::ref(kernel));  // slot 0 goes, slot 1 meets a full queue
  kernel.sent.clear();
  for (std::uint32_t slot = 0; slot < 3; ++slot) queue.put_latest(slot, frame(slot, 1));
  queue.flush(std::ref(kernel));
  ASSERT_EQ(kernel.sent.size(), 1u);
  EXPECT_EQ(kernel.sent[0].id, 1u) << "slot 1 must get its turn before slot 0 again";
}

TEST(TxQueue, RejectsUnknownSlot) {
  TxQueue queue(2);
  EXPECT_THROW(queue.put_latest(2, frame(1, 1)), std::out_of_range);
}

}  // namespace
}  // namespace mocap::rig::socketcan

#endif  // MOCAP_RIG_HAS_SOCKETCAN
