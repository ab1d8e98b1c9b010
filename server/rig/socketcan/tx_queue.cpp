#include "mocap/rig/socketcan/tx_queue.hpp"

#include <stdexcept>
#include <string>

namespace mocap::rig::socketcan {

TxQueue::TxQueue(std::size_t slot_count) : slots_(slot_count) {}

void TxQueue::push_control(const codec::CanFrame& frame) { control_.push_back(frame); }

void TxQueue::put_latest(std::size_t slot, const codec::CanFrame& frame) {
  if (slot >= slots_.size())
    throw std::out_of_range("CAN TX queue: slot " + std::to_string(slot) + " of " +
                            std::to_string(slots_.size()));
  if (slots_[slot]) ++superseded_;
  slots_[slot] = frame;
}

void TxQueue::drop_latest() {
  for (auto& slot : slots_) slot.reset();
}

std::size_t TxQueue::flush(const std::function<SendStatus(const codec::CanFrame&)>& send) {
  std::size_t sent = 0;
  while (!control_.empty()) {
    if (send(control_.front()) == SendStatus::queue_full) return sent;
    control_.pop_front();
    ++sent;
  }
  // Resume at the slot that last found the queue full, so under sustained pressure every
  // actuator gets its turn instead of the first ones starving the rest.
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const std::size_t index = (resume_slot_ + i) % slots_.size();
    auto& slot = slots_[index];
    if (!slot) continue;
    if (send(*slot) == SendStatus::queue_full) {
      resume_slot_ = index;
      return sent;
    }
    slot.reset();
    ++sent;
  }
  return sent;
}

bool TxQueue::empty() const { return control_.empty() && pending_latest() == 0; }

std::size_t TxQueue::pending_latest() const {
  std::size_t count = 0;
  for (const auto& slot : slots_) count += slot.has_value() ? 1 : 0;
  return count;
}

}  // namespace mocap::rig::socketcan
