#pragma once
// What waits to go out on one CAN socket when the kernel's TX queue is full (ENOBUFS/EAGAIN).
// Control frames (arm, disarm, e-stop) are kept in order and never dropped; setpoints live in
// one slot per actuator holding only the newest, so a backlog never replays stale motion.

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "mocap/rig/codec/can_frame.hpp"

namespace mocap::rig::socketcan {

enum class SendStatus { sent, queue_full };

class TxQueue {
 public:
  explicit TxQueue(std::size_t slot_count);

  void push_control(const codec::CanFrame& frame);
  // Replaces whatever the slot held and had not sent yet.
  void put_latest(std::size_t slot, const codec::CanFrame& frame);
  // Forgets unsent setpoints: after a disarm or e-stop no queued motion may follow.
  void drop_latest();

  // Sends control frames first (in order), then the slots (starting where the last flush stopped),
  // until `send` reports the kernel queue full; what was not sent stays queued. Returns frames
  // sent.
  std::size_t flush(const std::function<SendStatus(const codec::CanFrame&)>& send);

  bool empty() const;
  std::size_t pending_control() const { return control_.size(); }
  std::size_t pending_latest() const;
  // Setpoints overwritten in their slot before they could be sent.
  std::uint64_t superseded() const { return superseded_; }

 private:
  std::deque<codec::CanFrame> control_;
  std::vector<std::optional<codec::CanFrame>> slots_;
  std::size_t resume_slot_ = 0;
  std::uint64_t superseded_ = 0;
};

}  // namespace mocap::rig::socketcan
