// FrameParser: arbitrary chunking, framing errors and recovery.
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/protocol/wire.hpp"
#include "protocol_test_helpers.hpp"

namespace mocap::protocol {
namespace {

std::vector<Message> messages_of(const std::vector<NamedMessage>& samples) {
  std::vector<Message> messages;
  for (const auto& sample : samples) messages.push_back(sample.message);
  return messages;
}

std::vector<std::byte> frame_bytes(std::uint16_t type_code, std::uint32_t payload_size,
                                   std::uint16_t flags, std::uint32_t request_id) {
  std::vector<std::byte> bytes(kHeaderSize + payload_size, std::byte{0x5A});
  write_header(FrameHeader{payload_size, type_code, flags, request_id},
               std::span<std::byte, kHeaderSize>(bytes.data(), kHeaderSize));
  return bytes;
}

// The versions some sample is in, each with its samples.
std::vector<std::pair<std::uint16_t, std::vector<NamedMessage>>> samples_by_version() {
  std::vector<std::pair<std::uint16_t, std::vector<NamedMessage>>> versions;
  for (std::uint16_t version = kOldestProtocolVersion; version <= kProtocolVersion; ++version)
    if (auto samples = test::samples_of_version(version); !samples.empty())
      versions.emplace_back(version, std::move(samples));
  return versions;
}

TEST(FrameParser, OneByteAtATime) {
  for (const auto& [version, samples] : samples_by_version()) {
    SCOPED_TRACE(version);
    const auto stream = test::sample_stream(samples);
    FrameParser parser;
    parser.set_version(version);
    const auto parsed = test::parse_in_chunks(stream, {1}, parser);
    EXPECT_TRUE(parsed.failures.empty());
    EXPECT_EQ(parsed.messages, messages_of(samples));
    EXPECT_EQ(parser.buffered(), 0u);
  }
}

TEST(FrameParser, ManyFramesInOneChunk) {
  for (const auto& [version, samples] : samples_by_version()) {
    SCOPED_TRACE(version);
    const auto stream = test::sample_stream(samples);
    FrameParser parser;
    parser.set_version(version);
    const auto parsed = test::parse_in_chunks(stream, {stream.size()}, parser);
    EXPECT_TRUE(parsed.failures.empty());
    EXPECT_EQ(parsed.messages, messages_of(samples));
  }
}

TEST(FrameParser, SampleStreamsAreOfOneVersion) {
  // A parser decodes a stream in one version, so a stream of samples mixing versions is refused.
  EXPECT_THROW(test::sample_stream(sample_messages()), std::invalid_argument);
}

TEST(FrameParser, RandomChunkSizes) {
  const auto samples = test::samples_of_version(kProtocolVersion);
  std::vector<std::byte> stream;
  for (int repeat = 0; repeat < 5; ++repeat) {
    const auto once = test::sample_stream(samples);
    stream.insert(stream.end(), once.begin(), once.end());
  }
  std::mt19937 random(1234);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<std::size_t> sizes;
    std::uniform_int_distribution<std::size_t> size(1, 1 + static_cast<std::size_t>(trial) * 7);
    for (int i = 0; i < 64; ++i) sizes.push_back(size(random));
    FrameParser parser;
    const auto parsed = test::parse_in_chunks(stream, sizes, parser);
    ASSERT_TRUE(parsed.failures.empty());
    ASSERT_EQ(parsed.messages.size(), 5 * samples.size());
    for (std::size_t i = 0; i < parsed.messages.size(); ++i) {
      ASSERT_EQ(parsed.messages[i], samples[i % samples.size()].message) << "trial " << trial;
    }
  }
}

TEST(FrameParser, NeverConsumesPastTheFrame) {
  const auto samples = sample_messages();
  const auto first = test::encoded(samples[0].message);
  auto both = first;
  encode(samples[1].message, both);
  FrameParser parser;
  Message message;
  const ParseResult result = parser.parse(both, message);
  ASSERT_EQ(result.status, ParseStatus::complete);
  EXPECT_EQ(result.consumed, first.size());
  EXPECT_EQ(message, samples[0].message);
}

TEST(FrameParser, TruncatedFrameNeedsMore) {
  const auto samples = sample_messages();
  for (const auto& sample : samples) {
    SCOPED_TRACE(sample.name);
    const auto bytes = test::encoded(sample);
    for (std::size_t cut :
         {std::size_t{1}, std::size_t{4}, kHeaderSize - 1, kHeaderSize, bytes.size() - 1}) {
      if (cut >= bytes.size()) continue;
      FrameParser parser;
      parser.set_version(sample.version);
      Message message;
      const auto head = std::span<const std::byte>(bytes).first(cut);
      const ParseResult partial = parser.parse(head, message);
      EXPECT_EQ(partial.status, ParseStatus::need_more);
      EXPECT_EQ(partial.consumed, cut);
      EXPECT_EQ(parser.buffered(), cut);
      const ParseResult rest =
          parser.parse(std::span<const std::byte>(bytes).subspan(cut), message);
      ASSERT_EQ(rest.status, ParseStatus::complete) << rest.reason;
      EXPECT_EQ(rest.consumed, bytes.size() - cut);
      EXPECT_EQ(message, sample.message);
    }
  }
}

TEST(FrameParser, EmptyInputNeedsMore) {
  FrameParser parser;
  Message message;
  const ParseResult result = parser.parse({}, message);
  EXPECT_EQ(result.status, ParseStatus::need_more);
  EXPECT_EQ(result.consumed, 0u);
}

TEST(FrameParser, BadMagicIsFatalAtTheFirstWrongByte) {
  FrameParser parser;
  Message message;
  const auto http = test::bytes_of("GET / HTTP/1.1\r\n");
  const ParseResult result = parser.parse(http, message);
  EXPECT_EQ(result.status, ParseStatus::bad);
  EXPECT_EQ(result.error, ErrorCode::bad_magic);
  EXPECT_FALSE(result.recoverable);
  EXPECT_FALSE(result.header_valid);
  EXPECT_EQ(result.consumed, 1u);
  EXPECT_NE(result.reason.find("byte 0"), std::string::npos) << result.reason;
  EXPECT_TRUE(parser.failed());

  // Stays failed: the stream cannot be resynchronised.
  const auto valid = test::encoded(sample_messages()[0].message);
  const ParseResult again = parser.parse(valid, message);
  EXPECT_EQ(again.status, ParseStatus::bad);
  EXPECT_EQ(again.error, ErrorCode::bad_magic);
  EXPECT_EQ(again.consumed, 0u);

  parser.reset();
  EXPECT_FALSE(parser.failed());
  EXPECT_EQ(parser.parse(valid, message).status, ParseStatus::complete);
}

TEST(FrameParser, BadMagicDetectedAcrossChunks) {
  FrameParser parser;
  Message message;
  const auto good_prefix = test::bytes_of("MCA");
  EXPECT_EQ(parser.parse(good_prefix, message).status, ParseStatus::need_more);
  const auto wrong = test::bytes_of("Q");
  const ParseResult result = parser.parse(wrong, message);
  EXPECT_EQ(result.status, ParseStatus::bad);
  EXPECT_EQ(result.error, ErrorCode::bad_magic);
  EXPECT_EQ(result.consumed, 1u);
  EXPECT_NE(result.reason.find("byte 3"), std::string::npos) << result.reason;
}

TEST(FrameParser, OversizedLengthIsFatal) {
  const auto bytes =
      frame_bytes(static_cast<std::uint16_t>(MessageType::hello), kMaxPayloadSize + 1, 0, 77);
  FrameParser parser;
  Message message;
  const ParseResult result = parser.parse(std::span<const std::byte>(bytes).first(100), message);
  EXPECT_EQ(result.status, ParseStatus::bad);
  EXPECT_EQ(result.error, ErrorCode::frame_too_large);
  EXPECT_FALSE(result.recoverable);
  EXPECT_TRUE(result.header_valid);
  EXPECT_EQ(result.header.request_id, 77u);
  EXPECT_EQ(result.consumed, kHeaderSize);
  EXPECT_NE(result.reason.find("16777217"), std::string::npos) << result.reason;
  EXPECT_TRUE(parser.failed());
}

TEST(FrameParser, MaximumSizeIsAccepted) {
  // An unknown type of exactly the maximum size is skipped, not refused as oversized.
  const auto bytes = frame_bytes(0x7777, kMaxPayloadSize, 0, 1);
  FrameParser parser;
  Message message;
  const auto parsed = test::parse_in_chunks(bytes, {65536}, parser);
  ASSERT_EQ(parsed.failures.size(), 1u);
  EXPECT_EQ(parsed.failures[0].error, ErrorCode::unknown_type);
  EXPECT_LT(parser.buffered(), 1u + kHeaderSize) << "skipped payloads are not buffered";
}

TEST(FrameParser, CustomLimit) {
  FrameParser parser(100);
  Message message;
  const auto too_big = frame_bytes(static_cast<std::uint16_t>(MessageType::reload), 101, 0, 1);
  EXPECT_EQ(parser.parse(too_big, message).error, ErrorCode::frame_too_large);
  parser.reset();
  const auto fits = test::encoded(Message{1, Reload{std::string(98, 'k')}});
  ASSERT_EQ(fits.size(), kHeaderSize + 100);
  EXPECT_EQ(parser.parse(fits, message).status, ParseStatus::complete);
}

// A recoverable error in the middle of a stream: the frames around it still decode.
void expect_recovers(const std::vector<std::byte>& bad_frame, ErrorCode expected,
                     std::uint32_t request_id, std::uint16_t type_code) {
  const auto samples = sample_messages();
  std::vector<std::byte> stream;
  encode(samples[0].message, stream);
  stream.insert(stream.end(), bad_frame.begin(), bad_frame.end());
  encode(samples[1].message, stream);
  for (std::size_t chunk : {std::size_t{1}, std::size_t{3}, stream.size()}) {
    SCOPED_TRACE(chunk);
    FrameParser parser;
    const auto parsed = test::parse_in_chunks(stream, {chunk}, parser);
    ASSERT_EQ(parsed.failures.size(), 1u);
    const ParseResult& failure = parsed.failures[0];
    EXPECT_EQ(failure.error, expected);
    EXPECT_TRUE(failure.recoverable);
    EXPECT_TRUE(failure.header_valid);
    EXPECT_EQ(failure.header.request_id, request_id);
    EXPECT_EQ(failure.header.type_code, type_code);
    EXPECT_FALSE(failure.reason.empty());
    ASSERT_EQ(parsed.messages.size(), 2u);
    EXPECT_EQ(parsed.messages[0], samples[0].message);
    EXPECT_EQ(parsed.messages[1], samples[1].message);
  }
  // Fed whole, the bad frame is reported with exactly its own length consumed.
  FrameParser parser;
  Message message;
  const ParseResult result = parser.parse(bad_frame, message);
  EXPECT_EQ(result.consumed, bad_frame.size());
}

TEST(FrameParser, UnknownTypeIsSkipped) {
  expect_recovers(frame_bytes(0x7777, 40, 0, 12), ErrorCode::unknown_type, 12, 0x7777);
  expect_recovers(frame_bytes(0x7777, 0, 0, 13), ErrorCode::unknown_type, 13, 0x7777);
}

TEST(FrameParser, UndefinedFlagsAreSkipped) {
  expect_recovers(frame_bytes(static_cast<std::uint16_t>(MessageType::list_clips), 0, 0x8000, 5),
                  ErrorCode::bad_flags, 5, static_cast<std::uint16_t>(MessageType::list_clips));
}

TEST(FrameParser, MalformedPayloadIsSkipped) {
  // TIME needs 8 payload bytes; give it 3.
  expect_recovers(frame_bytes(static_cast<std::uint16_t>(MessageType::time_request), 3, 0, 21),
                  ErrorCode::malformed_payload, 21,
                  static_cast<std::uint16_t>(MessageType::time_request));
}

TEST(FrameParser, MalformedPayloadReasonNamesTheField) {
  auto bytes = test::encoded(
      Message{1, Query{"run", QueryMode::fit, PoseKind::world_tips, false, {}, {0.0}}});
  // Offsets: header 16, clip name 2+3, then mode.
  bytes[kHeaderSize + 5] = std::byte{7};
  FrameParser parser;
  Message message;
  const ParseResult result = parser.parse(bytes, message);
  ASSERT_EQ(result.status, ParseStatus::bad);
  EXPECT_EQ(result.error, ErrorCode::malformed_payload);
  EXPECT_EQ(result.reason, "QUERY.mode: must be 0..2, got 7");
}

TEST(FrameParser, LargeSplitPayload) {
  Poses poses;
  poses.layout = PoseLayout{PoseKind::world_transforms, true, {}, {}};
  for (std::uint16_t b = 0; b < 31; ++b) {
    poses.layout.bones.push_back(b);
    poses.layout.values_per_bone.push_back(14);
  }
  for (int t = 0; t < 500; ++t) poses.clip_times.push_back(t / 120.0);
  for (std::size_t i = 0; i < 500 * 31 * 14; ++i) poses.values.push_back(std::sin(0.001 * i));
  const Message original{42, poses};
  const auto bytes = test::encoded(original);
  ASSERT_GT(bytes.size(), 1u << 20);
  FrameParser parser;
  const auto parsed = test::parse_in_chunks(bytes, {4096, 1, 65536, 17}, parser);
  ASSERT_TRUE(parsed.failures.empty());
  ASSERT_EQ(parsed.messages.size(), 1u);
  EXPECT_EQ(parsed.messages[0], original);
}

}  // namespace
}  // namespace mocap::protocol
