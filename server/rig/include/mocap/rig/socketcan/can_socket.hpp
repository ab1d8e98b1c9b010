#pragma once
// A non-blocking CAN_RAW socket bound to one named interface, with kernel receive timestamps
// and the error frames of socketcan/can_error.hpp. Every failure names the interface.

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/socketcan/tx_queue.hpp"

namespace mocap::rig::socketcan {

// A BackendError of one CAN interface (opening, sending or receiving on it).
class CanSocketError : public BackendError {
 public:
  using BackendError::BackendError;
};

struct ReceivedFrame {
  enum class Kind { data, error, unsupported };  // unsupported: extended id or FD payload > 8
  Kind kind = Kind::data;
  codec::CanFrame frame;                     // Kind::data
  std::uint32_t raw_id = 0;                  // can_id as received (flags included)
  std::array<std::uint8_t, 8> error_data{};  // Kind::error
  std::chrono::nanoseconds kernel_time{0};   // CLOCK_REALTIME, from SO_TIMESTAMPNS
  bool fd = false;                           // arrived as a CAN FD frame
};

class CanSocket {
 public:
  // Opens and binds; throws CanSocketError when the interface does not exist, is not a CAN
  // interface, is down, or the kernel lacks CAN_RAW.
  explicit CanSocket(std::string interface);
  ~CanSocket();
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;
  CanSocket(CanSocket&& other) noexcept;
  CanSocket& operator=(CanSocket&& other) noexcept;

  int fd() const { return fd_; }
  const std::string& interface() const { return interface_; }
  int mtu() const { return mtu_; }
  bool fd_capable() const { return fd_capable_; }

  // queue_full on ENOBUFS/EAGAIN (the caller keeps the frame); throws on other errors.
  SendStatus send(const codec::CanFrame& frame);
  // The next pending frame, or nullopt when none is waiting.
  std::optional<ReceivedFrame> receive();

 private:
  [[noreturn]] void fail(const std::string& what, int error_number) const;

  std::string interface_;
  int fd_ = -1;
  int mtu_ = 0;
  bool fd_capable_ = false;
};

}  // namespace mocap::rig::socketcan
