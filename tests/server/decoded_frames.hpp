#pragma once
// Decodes a buffer of whole frames as the server wrote them; each must parse completely.

#include <gtest/gtest.h>

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "mocap/protocol/frame_parser.hpp"

namespace mocap::test {

inline std::vector<protocol::Message> decoded_frames(const std::vector<std::byte>& bytes) {
  protocol::FrameParser parser;
  std::vector<protocol::Message> messages;
  std::span<const std::byte> input(bytes);
  while (!input.empty()) {
    protocol::Message message;
    const protocol::ParseResult result = parser.parse(input, message);
    EXPECT_EQ(result.status, protocol::ParseStatus::complete) << result.reason;
    if (result.status != protocol::ParseStatus::complete) break;
    messages.push_back(std::move(message));
    input = input.subspan(result.consumed);
  }
  return messages;
}

}  // namespace mocap::test
