#pragma once
// The channels of a fitted clip as stored: one uniform cubic B-spline per channel (no knot
// vector, just a control point count) whose control points are integers of a per-channel bit
// width over a per-channel range:
//
//   c_i = minimum + step * q_i,   0 <= q_i < 2^bits  (bits 0: the channel is the constant minimum)
//   value(t) = minimum + step * sum_k b_k(x) q_{j+k}   (partition of unity)
//
// Codes are packed back to back, little-endian bit order, channel after channel. Evaluation
// reads four codes and the uniform basis: O(1), no allocation. Format: docs/splines.md.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace mocap::motion {

static_assert(std::endian::native == std::endian::little, "packed codes are read as LE words");

struct QuantizedChannel {
  std::uint32_t control_points = 4;  // >= 4 uniform control points over [0, duration]
  std::uint8_t bits = 0;             // 0..QuantizedChannels::kMaxBits
  float minimum = 0.0f;              // channel units
  float step = 0.0f;                 // finite, >= 0
};

class QuantizedChannels {
 public:
  static constexpr unsigned kMaxBits = 32;

  QuantizedChannels() = default;
  // codes[c] holds channels[c].control_points codes, each < 2^bits. Throws
  // std::invalid_argument naming the channel for a bad count, bit width, code or range, or a
  // duration that is not finite and > 0.
  QuantizedChannels(double duration, std::vector<QuantizedChannel> channels,
                    std::span<const std::vector<std::uint32_t>> codes);
  // From an already packed stream (as written by packed_codes()); same checks.
  QuantizedChannels(double duration, std::vector<QuantizedChannel> channels,
                    std::span<const std::uint8_t> packed);

  double duration() const noexcept { return duration_; }
  std::size_t channel_count() const noexcept { return channels_.size(); }
  const QuantizedChannel& channel(std::size_t c) const { return channels_.at(c); }
  std::span<const QuantizedChannel> descriptors() const noexcept { return channels_; }
  std::size_t total_control_points() const noexcept;
  std::size_t packed_bits() const noexcept { return total_bits_; }
  // ceil(packed_bits / 8) bytes: the stream as serialized.
  std::span<const std::uint8_t> packed_codes() const noexcept;

  std::uint32_t code(std::size_t c, std::size_t i) const noexcept;
  double control_point(std::size_t c, std::size_t i) const noexcept;

  // Channel c at time t, clamped to [0, duration].
  double value(std::size_t c, double t) const noexcept {
    const Decoder& d = decoders_[c];
    return d.minimum + d.step * code_blend(d, t);
  }
  // sum_k b_k q_{j+k} (value = minimum + step * blend), for callers that fold their own
  // scale into minimum and step.
  double blend(std::size_t c, double t) const noexcept { return code_blend(decoders_[c], t); }
  // Time derivatives (per second) of value() and blend() at t clamped to [0, duration]: the
  // spline's own derivative, one-sided at the two ends.
  double rate(std::size_t c, double t) const noexcept {
    const Decoder& d = decoders_[c];
    return d.step * code_blend_rate(d, t);
  }
  double blend_rate(std::size_t c, double t) const noexcept {
    return code_blend_rate(decoders_[c], t);
  }

 private:
  struct Decoder {
    double minimum = 0.0;
    double step = 0.0;
    double spans_per_second = 0.0;  // (n - 3) / duration
    double end = 0.0;               // n - 3, the largest u
    std::int64_t last_span = 0;     // n - 4
    std::uint64_t bit_offset = 0;
    std::uint64_t mask = 0;
    unsigned bits = 0;
  };

  void check_and_index();
  double code_blend(const Decoder& d, double t) const noexcept;
  double code_blend_rate(const Decoder& d, double t) const noexcept;
  std::uint32_t read(std::uint64_t bit, std::uint64_t mask) const noexcept;

  double duration_ = 1.0;
  std::vector<QuantizedChannel> channels_;
  std::vector<Decoder> decoders_;
  std::vector<std::uint8_t> packed_;  // + 8 zero bytes so every read can load a whole word
  std::size_t total_bits_ = 0;
};

inline std::uint32_t QuantizedChannels::read(std::uint64_t bit, std::uint64_t mask) const noexcept {
  std::uint64_t word;
  std::memcpy(&word, packed_.data() + (bit >> 3), sizeof word);
  return static_cast<std::uint32_t>((word >> (bit & 7)) & mask);
}

// sum_k b_k(x) q_{j+k} for the span holding t.
inline double QuantizedChannels::code_blend(const Decoder& d, double t) const noexcept {
  // Clamped so any t (NaN included: it reads as 0) stays inside; the last span takes u = n - 3.
  double u = t * d.spans_per_second;
  u = u > 0.0 ? u : 0.0;
  u = u < d.end ? u : d.end;
  std::int64_t j = static_cast<std::int64_t>(u);
  j = j < d.last_span ? j : d.last_span;
  const double x = u - static_cast<double>(j);
  const std::uint64_t bit = d.bit_offset + static_cast<std::uint64_t>(j) * d.bits;
  const double q0 = read(bit, d.mask);
  const double q1 = read(bit + d.bits, d.mask);
  const double q2 = read(bit + 2 * d.bits, d.mask);
  const double q3 = read(bit + 3 * d.bits, d.mask);
  const double x2 = x * x;
  const double x3 = x2 * x;
  const double w = 1.0 - x;
  // Uniform cubic basis (1-x)^3, 3x^3-6x^2+4, -3x^3+3x^2+3x+1, x^3, all over 6.
  return (w * w * w * q0 + (3.0 * x3 - 6.0 * x2 + 4.0) * q1 +
          (-3.0 * x3 + 3.0 * x2 + 3.0 * x + 1.0) * q2 + x3 * q3) *
         (1.0 / 6.0);
}

// d/dt of code_blend: the same span, the basis' derivatives times du/dt.
inline double QuantizedChannels::code_blend_rate(const Decoder& d, double t) const noexcept {
  double u = t * d.spans_per_second;
  u = u > 0.0 ? u : 0.0;
  u = u < d.end ? u : d.end;
  std::int64_t j = static_cast<std::int64_t>(u);
  j = j < d.last_span ? j : d.last_span;
  const double x = u - static_cast<double>(j);
  const std::uint64_t bit = d.bit_offset + static_cast<std::uint64_t>(j) * d.bits;
  const double q0 = read(bit, d.mask);
  const double q1 = read(bit + d.bits, d.mask);
  const double q2 = read(bit + 2 * d.bits, d.mask);
  const double q3 = read(bit + 3 * d.bits, d.mask);
  const double w = 1.0 - x;
  // Derivatives of the basis above: -(1-x)^2/2, 3x^2/2-2x, -3x^2/2+x+1/2, x^2/2.
  return (-0.5 * w * w * q0 + (1.5 * x - 2.0) * x * q1 + ((-1.5 * x + 1.0) * x + 0.5) * q2 +
          0.5 * x * x * q3) *
         d.spans_per_second;
}

}  // namespace mocap::motion
