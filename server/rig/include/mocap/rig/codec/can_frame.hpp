#pragma once
// A classic CAN 2.0 frame (11-bit identifiers), independent of any socket API.

#include <array>
#include <cstdint>
#include <span>

namespace mocap::rig::codec {

struct CanFrame {
  std::uint32_t id = 0;     // 11-bit standard identifier
  std::uint8_t length = 0;  // data length code, 0..8
  bool remote = false;      // RTR: a request for data, no payload
  std::array<std::uint8_t, 8> data{};

  std::span<const std::uint8_t> payload() const { return {data.data(), length}; }
  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

}  // namespace mocap::rig::codec
