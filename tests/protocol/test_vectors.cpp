// protocol/vectors/*.json: every vector decodes to its JSON fields and the fields encode back to
// the exact bytes; negative vectors produce the documented error. A Python client runs the same.
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "message_json.hpp"
#include "protocol_test_helpers.hpp"
#include "vectors.hpp"

namespace mocap::protocol {
namespace {

nlohmann::json load(const std::string& file) {
  const std::string path = std::string(MOCAP_PROTOCOL_VECTORS_DIR) + "/" + file;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return nlohmann::json::parse(in);
}

TEST(ProtocolVectors, MessagesDecodeAndEncodeExactly) {
  const auto document = load("messages.json");
  ASSERT_EQ(document.at("protocol_version"), kProtocolVersion);
  std::set<MessageType> covered;
  for (const auto& vector : document.at("vectors")) {
    const auto name = vector.at("name").get<std::string>();
    SCOPED_TRACE(name);
    const auto type = message_type_from_name(vector.at("type").get<std::string>());
    ASSERT_TRUE(type);
    EXPECT_EQ(vector.at("type_code").get<std::uint16_t>(), static_cast<std::uint16_t>(*type));
    covered.insert(*type);
    const auto bytes = from_hex(vector.at("hex").get<std::string>());
    // A vector of an older layout names its version (SPEC.md 8); its fields are that version's.
    const auto version = vector.value("version", kProtocolVersion);
    const Message expected{vector.at("request_id").get<std::uint32_t>(),
                           body_from_json(*type, vector.at("fields"), version)};

    // Decode, whole and byte by byte.
    FrameParser parser;
    parser.set_version(version);
    Message decoded;
    const ParseResult result = parser.parse(bytes, decoded);
    ASSERT_EQ(result.status, ParseStatus::complete) << result.reason;
    EXPECT_EQ(result.consumed, bytes.size());
    EXPECT_EQ(decoded, expected);
    const auto one_by_one = test::parse_in_chunks(bytes, {1}, parser);
    ASSERT_EQ(one_by_one.messages.size(), 1u);
    EXPECT_EQ(one_by_one.messages[0], expected);

    // Encode the JSON-described message.
    std::vector<std::byte> encoded;
    encode(expected, encoded, version);
    EXPECT_EQ(to_hex(encoded), vector.at("hex").get<std::string>());
  }
  for (MessageType type : all_message_types()) {
    EXPECT_TRUE(covered.count(type)) << "no vector for " << message_type_name(type);
  }
}

TEST(ProtocolVectors, NegativeVectorsFailAsDocumented) {
  const auto document = load("negative.json");
  std::set<std::string> errors;
  for (const auto& vector : document.at("vectors")) {
    SCOPED_TRACE(vector.at("name").get<std::string>());
    const auto bytes = from_hex(vector.at("hex").get<std::string>());
    const auto& expect = vector.at("expect");
    FrameParser parser;
    Message message;
    const ParseResult result = parser.parse(bytes, message);
    const auto status = expect.at("status").get<std::string>();
    EXPECT_EQ(result.consumed, expect.at("consumed").get<std::size_t>());
    if (status == "need_more") {
      EXPECT_EQ(result.status, ParseStatus::need_more);
      continue;
    }
    ASSERT_EQ(status, "bad");
    ASSERT_EQ(result.status, ParseStatus::bad);
    EXPECT_EQ(error_code_name(result.error), expect.at("error").get<std::string>());
    EXPECT_EQ(static_cast<std::uint16_t>(result.error), expect.at("code").get<std::uint16_t>());
    EXPECT_EQ(result.recoverable, expect.at("recoverable").get<bool>());
    EXPECT_EQ(is_fatal_framing_error(result.error), !result.recoverable);
    const auto field = expect.at("field").get<std::string>();
    if (!field.empty()) {
      EXPECT_EQ(result.reason.rfind(field, 0), 0u) << "reason: " << result.reason;
    }
    errors.insert(expect.at("error").get<std::string>());
  }
  for (const char* code :
       {"bad_magic", "frame_too_large", "unknown_type", "bad_flags", "malformed_payload"}) {
    EXPECT_TRUE(errors.count(code)) << "no negative vector for " << code;
  }
}

TEST(ProtocolVectors, CommittedFilesAreCurrent) {
  // Regenerate with: <build>/bin/mocap_protocol_vectors protocol/vectors
  EXPECT_EQ(load("messages.json"), make_message_vectors());
  EXPECT_EQ(load("negative.json"), make_negative_vectors());
}

TEST(ProtocolVectors, HexHelpers) {
  const std::vector<std::byte> bytes{std::byte{0x00}, std::byte{0xAB}, std::byte{0x7F}};
  EXPECT_EQ(to_hex(bytes), "00ab7f");
  EXPECT_EQ(from_hex("00AB7f"), bytes);
  EXPECT_THROW(from_hex("abc"), std::invalid_argument);
  EXPECT_THROW(from_hex("zz"), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::protocol
