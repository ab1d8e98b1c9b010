#pragma once
// One channel -> a quantized uniform cubic B-spline within a max-error bound, choosing the
// control point count and the bit width together for the fewest bits (private to the fitter).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "mocap/motion/quantized_channels.hpp"

namespace mocap::motion::detail {

struct ChannelEncoding {
  QuantizedChannel descriptor;
  std::vector<std::uint32_t> codes;
  double max_error = 0.0;  // max over samples of |quantized spline - sample|
  bool exhausted = false;  // already the most control points and bits the channel can get
  std::size_t cost_bits() const noexcept {
    return static_cast<std::size_t>(descriptor.control_points) * descriptor.bits;
  }
};

// Samples at frames 0..n-1 (uniform in time). The result meets max_error <= tolerance unless
// `exhausted` (a control point per sample and kMaxBits bits still miss it). `hint` is a
// control point count to start the search from (e.g. the previous encoding's), 0 for none.
ChannelEncoding encode_channel(std::span<const double> samples, double tolerance, std::size_t hint);

}  // namespace mocap::motion::detail
