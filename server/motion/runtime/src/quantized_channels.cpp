#include "mocap/motion/quantized_channels.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace mocap::motion {

namespace {

std::string channel_name(std::size_t c) {
  return "QuantizedChannels: channel " + std::to_string(c);
}

}  // namespace

QuantizedChannels::QuantizedChannels(double duration, std::vector<QuantizedChannel> channels,
                                     std::span<const std::vector<std::uint32_t>> codes)
    : duration_(duration), channels_(std::move(channels)) {
  if (codes.size() != channels_.size())
    throw std::invalid_argument("QuantizedChannels: " + std::to_string(codes.size()) +
                                " code arrays for " + std::to_string(channels_.size()) +
                                " channels");
  check_and_index();
  packed_.assign((total_bits_ + 7) / 8 + 8, 0);
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const QuantizedChannel& channel = channels_[c];
    if (codes[c].size() != channel.control_points)
      throw std::invalid_argument(channel_name(c) + ": " + std::to_string(codes[c].size()) +
                                  " codes for " + std::to_string(channel.control_points) +
                                  " control points");
    const Decoder& d = decoders_[c];
    for (std::size_t i = 0; i < codes[c].size(); ++i) {
      const std::uint64_t code = codes[c][i];
      if ((code & d.mask) != code)
        throw std::invalid_argument(channel_name(c) + ": code " + std::to_string(code) +
                                    " at control point " + std::to_string(i) + " needs more than " +
                                    std::to_string(d.bits) + " bits");
      std::uint64_t bit = d.bit_offset + i * d.bits;
      for (unsigned k = 0; k < d.bits; ++k, ++bit)
        if ((code >> k) & 1u) packed_[bit >> 3] |= static_cast<std::uint8_t>(1u << (bit & 7));
    }
  }
}

QuantizedChannels::QuantizedChannels(double duration, std::vector<QuantizedChannel> channels,
                                     std::span<const std::uint8_t> packed)
    : duration_(duration), channels_(std::move(channels)) {
  check_and_index();
  const std::size_t bytes = (total_bits_ + 7) / 8;
  if (packed.size() != bytes)
    throw std::invalid_argument("QuantizedChannels: packed codes are " +
                                std::to_string(packed.size()) + " bytes, the channels need " +
                                std::to_string(bytes));
  packed_.assign(packed.begin(), packed.end());
  packed_.resize(bytes + 8, 0);
}

void QuantizedChannels::check_and_index() {
  if (!std::isfinite(duration_) || duration_ <= 0.0)
    throw std::invalid_argument("QuantizedChannels: duration must be finite and > 0, got " +
                                std::to_string(duration_));
  decoders_.clear();
  decoders_.reserve(channels_.size());
  std::uint64_t offset = 0;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const QuantizedChannel& channel = channels_[c];
    if (channel.control_points < 4)
      throw std::invalid_argument(channel_name(c) + ": needs >= 4 control points, got " +
                                  std::to_string(channel.control_points));
    if (channel.bits > kMaxBits)
      throw std::invalid_argument(channel_name(c) + ": " + std::to_string(channel.bits) +
                                  " bits per code, at most " + std::to_string(kMaxBits));
    if (!std::isfinite(channel.minimum) || !std::isfinite(channel.step) || channel.step < 0.0f)
      throw std::invalid_argument(channel_name(c) + ": minimum and step must be finite, step >= 0");
    Decoder d;
    d.minimum = channel.minimum;
    d.step = channel.bits == 0 ? 0.0 : static_cast<double>(channel.step);
    d.spans_per_second = static_cast<double>(channel.control_points - 3) / duration_;
    d.end = static_cast<double>(channel.control_points - 3);
    d.last_span = static_cast<std::int64_t>(channel.control_points) - 4;
    d.bit_offset = offset;
    d.bits = channel.bits;
    d.mask = channel.bits == 0 ? 0 : (~std::uint64_t{0} >> (64 - channel.bits));
    offset += static_cast<std::uint64_t>(channel.control_points) * channel.bits;
    decoders_.push_back(d);
  }
  total_bits_ = offset;
}

std::size_t QuantizedChannels::total_control_points() const noexcept {
  std::size_t total = 0;
  for (const QuantizedChannel& channel : channels_) total += channel.control_points;
  return total;
}

std::span<const std::uint8_t> QuantizedChannels::packed_codes() const noexcept {
  return std::span<const std::uint8_t>(packed_).first((total_bits_ + 7) / 8);
}

std::uint32_t QuantizedChannels::code(std::size_t c, std::size_t i) const noexcept {
  const Decoder& d = decoders_[c];
  return read(d.bit_offset + i * d.bits, d.mask);
}

double QuantizedChannels::control_point(std::size_t c, std::size_t i) const noexcept {
  const Decoder& d = decoders_[c];
  return d.minimum + d.step * code(c, i);
}

}  // namespace mocap::motion
