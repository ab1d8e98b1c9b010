// wire_safe_text: any bytes in, valid UTF-8 within the str limit out, so a server-built ERROR
// that quotes outside input always encodes.
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/text.hpp"

namespace mocap::protocol {
namespace {

const std::string kFffd = "\xEF\xBF\xBD";
const std::string kEllipsis = "\xE2\x80\xA6";

std::string repeat(const std::string& piece, std::size_t times) {
  std::string out;
  for (std::size_t i = 0; i < times; ++i) out += piece;
  return out;
}

// The text encodes as an ERROR and decodes back unchanged.
void expect_round_trips_as_error_text(const std::string& text) {
  std::vector<std::byte> frame;
  ASSERT_NO_THROW(encode(Message{7, Error{ErrorCode::unknown_clip, 0x12, text}}, frame));
  FrameParser parser;
  Message decoded;
  const ParseResult result = parser.parse(frame, decoded);
  ASSERT_EQ(result.status, ParseStatus::complete) << result.reason;
  EXPECT_EQ(std::get<Error>(decoded.body).text, text);
}

TEST(WireSafeText, ValidTextThatFitsIsUnchanged) {
  for (const std::string& text :
       {std::string(), std::string("no clip named \"jog\""), std::string("x\xC3\xA9\xE2\x82\xAC"),
        std::string("\xF0\x9F\x8F\x83 run"), std::string("nul\0inside", 10)}) {
    EXPECT_TRUE(is_valid_utf8(text));
    EXPECT_EQ(wire_safe_text(text), text);
  }
}

TEST(WireSafeText, EveryInvalidByteBecomesOneReplacementCharacter) {
  struct Case {
    std::string in, out;
  };
  const Case cases[] = {
      {"a\xFF"
       "b",
       "a" + kFffd + "b"},                                  // never valid in UTF-8
      {"\x80", kFffd},                                      // lone continuation byte
      {"x\xC3", "x" + kFffd},                               // sequence cut by the end
      {"\xC3(", kFffd + "("},                               // lead without its continuation
      {"\xC0\xAF", kFffd + kFffd},                          // overlong '/'
      {"\xE0\x80\xAF", kFffd + kFffd + kFffd},              // overlong, three bytes
      {"\xED\xA0\x80", kFffd + kFffd + kFffd},              // UTF-16 surrogate U+D800
      {"\xF4\x90\x80\x80", kFffd + kFffd + kFffd + kFffd},  // U+110000, beyond Unicode
      {"ok \xC3\xA9 \xFE", "ok \xC3\xA9 " + kFffd},
  };
  for (const Case& c : cases) {
    EXPECT_FALSE(is_valid_utf8(c.in));
    const std::string safe = wire_safe_text(c.in);
    EXPECT_EQ(safe, c.out);
    EXPECT_TRUE(is_valid_utf8(safe));
  }
}

TEST(WireSafeText, LongTextIsCutAtACodePointBoundaryAndMarked) {
  // The clip name that used to end the server, whose ERROR text was cut at byte 60000 in the
  // middle of an "é".
  const std::string name = "x" + repeat("\xC3\xA9", 32000);
  const std::string text = "GET_SKELETON.clip: no clip named \"" + name + "\"";
  for (const std::size_t limit : {std::size_t{60000}, std::size_t{60001}}) {
    const std::string safe = wire_safe_text(text, limit);
    EXPECT_LE(safe.size(), limit);
    EXPECT_GE(safe.size(), limit - 4);  // nothing dropped beyond the last code point
    EXPECT_TRUE(is_valid_utf8(safe));
    EXPECT_TRUE(safe.ends_with(kEllipsis));
    EXPECT_EQ(safe.substr(0, 34), text.substr(0, 34));
    expect_round_trips_as_error_text(safe);
  }
  // Beyond what a str field can carry at all: cut within 65535 bytes.
  const std::string longer = text + repeat("\xE2\x82\xAC", 1000);
  ASSERT_GT(longer.size(), kMaxStrBytes);
  const std::string safe = wire_safe_text(longer);
  EXPECT_LE(safe.size(), kMaxStrBytes);
  EXPECT_TRUE(is_valid_utf8(safe));
  expect_round_trips_as_error_text(safe);

  // Every small limit, across 1-, 2-, 3- and 4-byte characters.
  const std::string mixed = "a\xC3\xA9\xE2\x82\xAC\xF0\x9F\x8F\x83z";  // 1+2+3+4+1 bytes
  for (std::size_t limit = 0; limit <= mixed.size() + 1; ++limit) {
    const std::string cut = wire_safe_text(mixed, limit);
    EXPECT_LE(cut.size(), limit) << limit;
    EXPECT_TRUE(is_valid_utf8(cut)) << limit;
    if (limit >= mixed.size()) {
      EXPECT_EQ(cut, mixed);
    } else if (limit >= 3) {
      EXPECT_TRUE(cut.ends_with(kEllipsis)) << limit;
      EXPECT_EQ(mixed.substr(0, cut.size() - 3), cut.substr(0, cut.size() - 3)) << limit;
    }
  }
}

TEST(WireSafeText, ReplacementsCountAgainstTheLimit) {
  // 40000 invalid bytes become 120000 bytes of U+FFFD: still cut within the limit.
  const std::string safe = wire_safe_text(std::string(40000, '\xFF'));
  EXPECT_LE(safe.size(), kMaxStrBytes);
  EXPECT_TRUE(is_valid_utf8(safe));
  expect_round_trips_as_error_text(safe);
}

TEST(WireSafeText, RandomBytesAlwaysComeOutEncodable) {
  std::mt19937 random(17);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, 300);
  std::uniform_int_distribution<std::size_t> limit(0, 200);
  for (int round = 0; round < 2000; ++round) {
    std::string text(length(random), '\0');
    for (char& c : text) c = static_cast<char>(byte(random));
    const std::size_t max_bytes = limit(random);
    const std::string safe = wire_safe_text(text, max_bytes);
    ASSERT_LE(safe.size(), max_bytes);
    ASSERT_TRUE(is_valid_utf8(safe));
    if (is_valid_utf8(text) && text.size() <= max_bytes) {
      ASSERT_EQ(safe, text);
    }
  }
}

}  // namespace
}  // namespace mocap::protocol
