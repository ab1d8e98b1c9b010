// FrameParser::set_limits: the fatal size limit and the decode limit, under which a large frame
// is accepted (skipped unread, recoverable) without being buffered.
#include <gtest/gtest.h>

#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::protocol {
namespace {

std::vector<std::byte> hello_frame(std::size_t client_name_bytes, std::uint32_t request_id = 1) {
  std::vector<std::byte> frame;
  encode(Message{request_id, Hello{{1}, std::string(client_name_bytes, 'c')}}, frame);
  return frame;
}

TEST(FrameParserLimits, AFrameAboveTheDecodeLimitIsSkippedUnreadAndTheNextOneParses) {
  FrameParser parser(kMaxPayloadSize);
  parser.set_limits(kMaxPayloadSize, 1000);
  auto stream = hello_frame(5000, 3);
  const auto small = hello_frame(10, 4);
  stream.insert(stream.end(), small.begin(), small.end());
  Message message;
  // Fed in pieces, as a socket delivers it.
  std::span<const std::byte> input(stream);
  std::size_t offset = 0;
  ParseResult result;
  for (;;) {
    const std::size_t take = std::min<std::size_t>(700, input.size() - offset);
    result = parser.parse(input.subspan(offset, take), message);
    offset += result.consumed;
    if (result.status != ParseStatus::need_more) break;
  }
  ASSERT_EQ(result.status, ParseStatus::bad);
  EXPECT_TRUE(result.oversized);
  EXPECT_TRUE(result.recoverable);
  EXPECT_EQ(result.error, ErrorCode::malformed_payload);
  EXPECT_EQ(result.header.request_id, 3u);
  EXPECT_EQ(result.header.type_code, static_cast<std::uint16_t>(MessageType::hello));
  EXPECT_EQ(offset, kHeaderSize + 5006);  // version count, one version, name length, name
  result = parser.parse(input.subspan(offset), message);
  ASSERT_EQ(result.status, ParseStatus::complete) << result.reason;
  EXPECT_EQ(message.request_id, 4u);
}

TEST(FrameParserLimits, RaisingAndLoweringTheSizeLimit) {
  FrameParser parser(1024);
  Message message;
  // Within 16 MiB but above 1024: fatal at the default limit...
  const auto big = hello_frame(3000);
  ParseResult result = parser.parse(big, message);
  EXPECT_EQ(result.status, ParseStatus::bad);
  EXPECT_EQ(result.error, ErrorCode::frame_too_large);
  EXPECT_FALSE(result.recoverable);
  // ...accepted once the limit is raised (a server before WELCOME),
  parser.reset();
  parser.set_limits(kMaxPayloadSize, kMaxPayloadSize);
  EXPECT_EQ(parser.max_payload_size(), kMaxPayloadSize);
  result = parser.parse(big, message);
  ASSERT_EQ(result.status, ParseStatus::complete) << result.reason;
  EXPECT_EQ(std::get<Hello>(message.body).client_name.size(), 3000u);
  // ...and fatal again after it is lowered for the following frames.
  parser.set_limits(1024, 1024);
  result = parser.parse(big, message);
  EXPECT_EQ(result.error, ErrorCode::frame_too_large);
}

TEST(FrameParserLimits, TheDecodeLimitNeverExceedsTheSizeLimit) {
  FrameParser parser;
  parser.set_limits(2048, kMaxPayloadSize);
  Message message;
  const ParseResult result = parser.parse(hello_frame(3000), message);
  EXPECT_EQ(result.error, ErrorCode::frame_too_large);
  EXPECT_FALSE(result.oversized);
}

}  // namespace
}  // namespace mocap::protocol
