#pragma once
// Little/big-endian packing helpers shared by the codecs (bit-exact, no type punning).

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>

namespace mocap::rig::codec::detail {

inline void put_u16_le(std::uint8_t* out, std::uint16_t value) {
  out[0] = static_cast<std::uint8_t>(value & 0xFF);
  out[1] = static_cast<std::uint8_t>(value >> 8);
}
inline void put_u16_be(std::uint8_t* out, std::uint16_t value) {
  out[0] = static_cast<std::uint8_t>(value >> 8);
  out[1] = static_cast<std::uint8_t>(value & 0xFF);
}
inline void put_u32_le(std::uint8_t* out, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF);
}
inline std::uint16_t get_u16_le(const std::uint8_t* in) {
  return static_cast<std::uint16_t>(in[0] | (in[1] << 8));
}
inline std::uint32_t get_u32_le(const std::uint8_t* in) {
  return static_cast<std::uint32_t>(in[0]) | (static_cast<std::uint32_t>(in[1]) << 8) |
         (static_cast<std::uint32_t>(in[2]) << 16) | (static_cast<std::uint32_t>(in[3]) << 24);
}
inline void put_f32_le(std::uint8_t* out, float value) {
  put_u32_le(out, std::bit_cast<std::uint32_t>(value));
}
inline float get_f32_le(const std::uint8_t* in) { return std::bit_cast<float>(get_u32_le(in)); }

}  // namespace mocap::rig::codec::detail
