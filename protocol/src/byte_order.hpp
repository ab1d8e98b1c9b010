#pragma once
// Little-endian loads and stores of fixed-width integers and doubles, alignment-free.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace mocap::protocol::detail {

template <class T>
constexpr T byte_swap(T value) noexcept {
  static_assert(std::is_unsigned_v<T>);
  T swapped = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    swapped = static_cast<T>((swapped << 8) | ((value >> (8 * i)) & 0xFF));
  }
  return swapped;
}

template <class T>
using UnsignedOfSize = std::conditional_t<
    sizeof(T) == 1, std::uint8_t,
    std::conditional_t<sizeof(T) == 2, std::uint16_t,
                       std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;

template <class T>
inline void store_le(std::byte* out, T value) noexcept {
  auto bits = std::bit_cast<UnsignedOfSize<T>>(value);
  if constexpr (std::endian::native == std::endian::big) bits = byte_swap(bits);
  std::memcpy(out, &bits, sizeof bits);
}

template <class T>
inline T load_le(const std::byte* in) noexcept {
  UnsignedOfSize<T> bits;
  std::memcpy(&bits, in, sizeof bits);
  if constexpr (std::endian::native == std::endian::big) bits = byte_swap(bits);
  return std::bit_cast<T>(bits);
}

// Bulk copies of doubles: a plain memcpy on little-endian hosts.
inline void store_le_doubles(std::byte* out, const double* values, std::size_t count) noexcept {
  if constexpr (std::endian::native == std::endian::little) {
    if (count != 0) std::memcpy(out, values, count * sizeof(double));
  } else {
    for (std::size_t i = 0; i < count; ++i) store_le(out + 8 * i, values[i]);
  }
}

inline void load_le_doubles(const std::byte* in, double* values, std::size_t count) noexcept {
  if constexpr (std::endian::native == std::endian::little) {
    if (count != 0) std::memcpy(values, in, count * sizeof(double));
  } else {
    for (std::size_t i = 0; i < count; ++i) values[i] = load_le<double>(in + 8 * i);
  }
}

}  // namespace mocap::protocol::detail
