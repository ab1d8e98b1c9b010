#pragma once
// Small helpers shared by the protocol tests.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "sample_messages.hpp"

namespace mocap::protocol::test {

inline std::vector<std::byte> encoded(const Message& message,
                                      std::uint16_t version = kProtocolVersion) {
  std::vector<std::byte> bytes;
  encode(message, bytes, version);
  return bytes;
}

// A sample in the layout of its own version.
inline std::vector<std::byte> encoded(const NamedMessage& sample) {
  return encoded(sample.message, sample.version);
}

// The samples of one protocol version (a stream is decoded in one version).
inline std::vector<NamedMessage> samples_of_version(std::uint16_t version) {
  std::vector<NamedMessage> samples;
  for (NamedMessage& sample : sample_messages())
    if (sample.version == version) samples.push_back(std::move(sample));
  return samples;
}

// The samples, each in its version's layout, concatenated into one stream; they must share one
// version, the one a parser of the stream is set to.
inline std::vector<std::byte> sample_stream(const std::vector<NamedMessage>& samples) {
  std::vector<std::byte> bytes;
  for (const auto& sample : samples) {
    if (sample.version != samples.front().version)
      throw std::invalid_argument("sample_stream: " + sample.name + " is in version " +
                                  std::to_string(sample.version) + ", the stream in version " +
                                  std::to_string(samples.front().version));
    encode(sample.message, bytes, sample.version);
  }
  return bytes;
}

struct Parsed {
  std::vector<Message> messages;
  std::vector<ParseResult> failures;
};

// Feeds `bytes` in chunks whose sizes cycle through `chunk_sizes`; collects every complete
// message and every bad result. Checks the parser's consumption contract on the way.
inline Parsed parse_in_chunks(std::span<const std::byte> bytes,
                              const std::vector<std::size_t>& chunk_sizes, FrameParser& parser) {
  Parsed parsed;
  std::size_t offset = 0;
  std::size_t chunk_index = 0;
  while (offset < bytes.size()) {
    const std::size_t size =
        std::min(chunk_sizes[chunk_index++ % chunk_sizes.size()], bytes.size() - offset);
    auto chunk = bytes.subspan(offset, size);
    offset += size;
    while (!chunk.empty()) {
      Message message;
      const ParseResult result = parser.parse(chunk, message);
      EXPECT_LE(result.consumed, chunk.size());
      if (result.status == ParseStatus::need_more) {
        EXPECT_EQ(result.consumed, chunk.size()) << "need_more must consume the whole chunk";
        break;
      }
      if (result.status == ParseStatus::complete) {
        parsed.messages.push_back(std::move(message));
      } else {
        parsed.failures.push_back(result);
        if (!result.recoverable) return parsed;
      }
      chunk = chunk.subspan(result.consumed);
    }
  }
  return parsed;
}

inline std::vector<std::byte> bytes_of(std::string_view text) {
  std::vector<std::byte> bytes;
  for (char c : text) bytes.push_back(static_cast<std::byte>(c));
  return bytes;
}

}  // namespace mocap::protocol::test

namespace mocap::protocol::test {

// Hand-assembled little-endian payload bytes, independent of the encoder.
class Bytes {
 public:
  Bytes& u8(std::uint8_t v) { return le(v); }
  Bytes& u16(std::uint16_t v) { return le(v); }
  Bytes& u32(std::uint32_t v) { return le(v); }
  Bytes& i32(std::int32_t v) { return le(static_cast<std::uint32_t>(v)); }
  Bytes& u64(std::uint64_t v) { return le(v); }
  Bytes& f64(double v) { return le(std::bit_cast<std::uint64_t>(v)); }
  Bytes& str(std::string_view s) {
    u16(static_cast<std::uint16_t>(s.size()));
    for (char c : s) bytes_.push_back(static_cast<std::byte>(c));
    return *this;
  }
  const std::vector<std::byte>& bytes() const { return bytes_; }
  operator std::span<const std::byte>() const { return bytes_; }

 private:
  template <class T>
  Bytes& le(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      bytes_.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFF));
    }
    return *this;
  }
  std::vector<std::byte> bytes_;
};

}  // namespace mocap::protocol::test
