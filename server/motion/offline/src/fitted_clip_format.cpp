#include "mocap/motion/fitted_clip_format.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace mocap::motion {

namespace {

constexpr std::array<std::uint8_t, 4> kMagic{'M', 'Q', 'F', 'C'};
constexpr std::size_t kHeaderBytes = 4 + 2 + 1 + 4 + 8 + 4;
constexpr std::size_t kChannelBytes = 4 + 1 + 4 + 4;

class Writer {
 public:
  explicit Writer(std::size_t capacity) { bytes_.reserve(capacity); }
  template <typename T>
  void put(T value) {
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));  // the host is little-endian (quantized_channels.hpp)
    bytes_.insert(bytes_.end(), raw, raw + sizeof(T));
  }
  void put_bytes(std::span<const std::uint8_t> data) {
    bytes_.insert(bytes_.end(), data.begin(), data.end());
  }
  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<std::uint8_t> bytes_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  std::span<const std::uint8_t> get_bytes(std::size_t count, const char* what) {
    need(count, what);
    const std::span<const std::uint8_t> out = bytes_.subspan(offset_, count);
    offset_ += count;
    return out;
  }
  std::size_t offset() const noexcept { return offset_; }
  std::size_t remaining() const noexcept { return bytes_.size() - offset_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument("fitted clip: byte " + std::to_string(offset_) + ": " + what);
  }

 private:
  void need(std::size_t count, const char* what) const {
    if (remaining() < count)
      fail(std::string("truncated: ") + what + " needs " + std::to_string(count) + " bytes, " +
           std::to_string(remaining()) + " left");
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t offset_ = 0;
};

}  // namespace

std::size_t encoded_fitted_clip_size(const QuantizedChannels& channels) noexcept {
  return kHeaderBytes + channels.channel_count() * kChannelBytes + channels.packed_codes().size();
}

std::vector<std::uint8_t> encode_fitted_clip(const FittedClip& clip) {
  const QuantizedChannels& channels = clip.channels();
  Writer out(encoded_fitted_clip_size(channels));
  out.put_bytes(kMagic);
  out.put<std::uint16_t>(kFittedClipFormatVersion);
  out.put<std::uint8_t>(clip.angle_unit() == AngleUnit::degrees ? 0 : 1);
  out.put<std::uint32_t>(static_cast<std::uint32_t>(clip.frame_count()));
  out.put<double>(clip.fps());
  out.put<std::uint32_t>(static_cast<std::uint32_t>(channels.channel_count()));
  for (const QuantizedChannel& channel : channels.descriptors()) {
    out.put<std::uint32_t>(channel.control_points);
    out.put<std::uint8_t>(channel.bits);
    out.put<float>(channel.minimum);
    out.put<float>(channel.step);
  }
  out.put_bytes(channels.packed_codes());
  return out.take();
}

FittedClip decode_fitted_clip(const Skeleton& skeleton, std::span<const std::uint8_t> bytes) {
  Reader in(bytes);
  const std::span<const std::uint8_t> magic = in.get_bytes(4, "magic");
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin()))
    throw std::invalid_argument("fitted clip: byte 0: not a fitted clip (magic is not MQFC)");
  const auto version = in.get<std::uint16_t>("version");
  if (version != kFittedClipFormatVersion)
    in.fail("format version " + std::to_string(version) + ", this build reads version " +
            std::to_string(kFittedClipFormatVersion));
  const auto unit_code = in.get<std::uint8_t>("angle unit");
  if (unit_code > 1) in.fail("angle unit " + std::to_string(unit_code) + " (0 deg, 1 rad)");
  const AngleUnit unit = unit_code == 0 ? AngleUnit::degrees : AngleUnit::radians;
  const auto frames = in.get<std::uint32_t>("frame count");
  const auto fps = in.get<double>("fps");
  if (frames < 2) in.fail("frame count " + std::to_string(frames) + " (needs >= 2)");
  if (!(fps > 0.0) || !std::isfinite(fps)) in.fail("fps must be finite and > 0");
  const auto count = in.get<std::uint32_t>("channel count");
  if (count != skeleton.channel_count())
    in.fail(std::to_string(count) + " channels, the skeleton has " +
            std::to_string(skeleton.channel_count()));
  std::vector<QuantizedChannel> descriptors(count);
  for (std::size_t c = 0; c < descriptors.size(); ++c) {
    QuantizedChannel& channel = descriptors[c];
    channel.control_points = in.get<std::uint32_t>("channel control points");
    if (channel.control_points < 4)
      in.fail("channel " + std::to_string(c) + ": " + std::to_string(channel.control_points) +
              " control points (needs >= 4)");
    channel.bits = in.get<std::uint8_t>("channel bits");
    if (channel.bits > QuantizedChannels::kMaxBits)
      in.fail("channel " + std::to_string(c) + ": " + std::to_string(channel.bits) +
              " bits per code, at most " + std::to_string(QuantizedChannels::kMaxBits));
    channel.minimum = in.get<float>("channel minimum");
    channel.step = in.get<float>("channel step");
  }
  std::size_t total_bits = 0;
  for (const QuantizedChannel& channel : descriptors)
    total_bits += static_cast<std::size_t>(channel.control_points) * channel.bits;
  const std::size_t packed_bytes = (total_bits + 7) / 8;
  if (in.remaining() != packed_bytes)
    in.fail(std::to_string(in.remaining()) + " bytes of codes, the channels need " +
            std::to_string(packed_bytes));
  const std::span<const std::uint8_t> packed = in.get_bytes(packed_bytes, "codes");
  const double duration = static_cast<double>(frames - 1) / fps;
  QuantizedChannels channels(duration, std::move(descriptors), packed);

  FitReport report;
  report.frame_count = frames;
  report.channel_count = count;
  report.raw_values = static_cast<std::size_t>(frames) * count;
  report.raw_bytes = report.raw_values * sizeof(float);
  report.bytes = bytes.size();
  for (const QuantizedChannel& channel : channels.descriptors()) {
    ChannelFitReport entry;
    entry.control_points = channel.control_points;
    entry.bits = channel.bits;
    report.control_points += entry.control_points;
    report.channels.push_back(entry);
  }
  return FittedClip(skeleton, unit, fps, frames, std::move(channels), std::move(report));
}

}  // namespace mocap::motion
