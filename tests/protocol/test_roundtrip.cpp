// Every message type survives encode -> parse unchanged, and the JSON form round-trips.
#include <algorithm>
#include <set>
#include <stdexcept>

#include <gtest/gtest.h>

#include "message_json.hpp"
#include "mocap/protocol/decode.hpp"
#include "protocol_test_helpers.hpp"

namespace mocap::protocol {
namespace {

TEST(ProtocolRoundTrip, SamplesCoverEveryMessageType) {
  std::set<MessageType> covered;
  for (const auto& sample : sample_messages()) covered.insert(message_type(sample.message.body));
  for (MessageType type : all_message_types()) {
    EXPECT_TRUE(covered.count(type)) << "no sample for " << message_type_name(type);
  }
  EXPECT_EQ(all_message_types().size(), std::variant_size_v<Body>);
}

TEST(ProtocolRoundTrip, EveryMessageDecodesToItself) {
  for (const auto& sample : sample_messages()) {
    SCOPED_TRACE(sample.name);
    const auto bytes = test::encoded(sample);
    ASSERT_GE(bytes.size(), kHeaderSize);
    const FrameHeader header =
        read_header(std::span<const std::byte, kHeaderSize>(bytes.data(), kHeaderSize));
    EXPECT_EQ(header.payload_size, bytes.size() - kHeaderSize);
    EXPECT_EQ(header.type_code, static_cast<std::uint16_t>(message_type(sample.message.body)));
    EXPECT_EQ(header.flags, 0);
    EXPECT_EQ(header.request_id, sample.message.request_id);

    FrameParser parser;
    parser.set_version(sample.version);
    Message decoded;
    const ParseResult result = parser.parse(bytes, decoded);
    ASSERT_EQ(result.status, ParseStatus::complete) << result.reason;
    EXPECT_EQ(result.consumed, bytes.size());
    EXPECT_EQ(result.header, header);
    EXPECT_EQ(decoded, sample.message);
    // Re-encoding the decoded message reproduces the bytes exactly.
    EXPECT_EQ(test::encoded(decoded, sample.version), bytes);
  }
}

TEST(ProtocolRoundTrip, TypeNamesAndCodesAreConsistent) {
  for (MessageType type : all_message_types()) {
    EXPECT_EQ(message_type_from_code(static_cast<std::uint16_t>(type)), type);
    EXPECT_EQ(message_type_from_name(message_type_name(type)), type);
    EXPECT_EQ(message_type(make_body(type)), type);
  }
  // Exactly the listed codes are types: every other code of 16 bits is not.
  std::size_t known = 0;
  for (std::uint32_t code = 0; code <= 0xFFFF; ++code)
    known += message_type_from_code(static_cast<std::uint16_t>(code)).has_value() ? 1 : 0;
  EXPECT_EQ(known, all_message_types().size());
  EXPECT_FALSE(message_type_from_code(0x0000));
  EXPECT_FALSE(message_type_from_code(0x0004));
  EXPECT_FALSE(message_type_from_code(0x0060));
  EXPECT_FALSE(message_type_from_code(0x7777));
  for (ErrorCode code : all_error_codes()) {
    EXPECT_EQ(error_code_from_name(error_code_name(code)), code);
  }
  EXPECT_EQ(error_code_name(static_cast<ErrorCode>(999)), "unknown");
  EXPECT_TRUE(is_fatal_framing_error(ErrorCode::bad_magic));
  EXPECT_TRUE(is_fatal_framing_error(ErrorCode::frame_too_large));
  EXPECT_FALSE(is_fatal_framing_error(ErrorCode::unknown_type));
  EXPECT_FALSE(is_fatal_framing_error(ErrorCode::malformed_payload));
}

TEST(ProtocolRoundTrip, EncodeAppendsAfterExistingBytes) {
  const auto samples = sample_messages();
  std::vector<std::byte> out{std::byte{0xAA}, std::byte{0xBB}};
  encode(samples.front().message, out);
  encode(samples.back().message, out);
  ASSERT_GT(out.size(), 2u);
  EXPECT_EQ(out[0], std::byte{0xAA});
  EXPECT_EQ(out[1], std::byte{0xBB});
  const auto first = test::encoded(samples.front().message);
  const auto second = test::encoded(samples.back().message);
  ASSERT_EQ(out.size(), 2 + first.size() + second.size());
  EXPECT_TRUE(std::equal(first.begin(), first.end(), out.begin() + 2));
  EXPECT_TRUE(std::equal(second.begin(), second.end(),
                         out.begin() + 2 + static_cast<std::ptrdiff_t>(first.size())));
}

TEST(ProtocolRoundTrip, JsonFormRoundTrips) {
  for (const auto& sample : sample_messages()) {
    SCOPED_TRACE(sample.name);
    const MessageType type = message_type(sample.message.body);
    const auto fields = body_to_json(sample.message.body, sample.version);
    EXPECT_EQ(body_from_json(type, fields, sample.version), sample.message.body);
    // Through text too, as a Python client would see it.
    EXPECT_EQ(body_from_json(type, nlohmann::json::parse(fields.dump()), sample.version),
              sample.message.body);
  }
}

// A sample of an older version is encoded, and decodes, in that version's layout only.
TEST(ProtocolRoundTrip, OlderVersionSamplesUseTheirLayout) {
  std::size_t older = 0;
  for (const auto& sample : sample_messages()) {
    if (sample.version == kProtocolVersion) continue;
    SCOPED_TRACE(sample.name);
    ++older;
    const auto bytes = test::encoded(sample);
    FrameParser own;
    own.set_version(sample.version);
    Message decoded;
    ASSERT_EQ(own.parse(bytes, decoded).status, ParseStatus::complete);
    EXPECT_EQ(decoded, sample.message);
    FrameParser newest;
    EXPECT_EQ(newest.parse(bytes, decoded).status, ParseStatus::bad);
  }
  EXPECT_GT(older, 0u) << "no sample of an older version (clips_version_1)";
}

// From version 2 on a CLIPS entry's loop window is required in the JSON form, and in version 1
// it is not a field (SPEC.md 5.5, 8): neither is silently taken as 0.
TEST(ProtocolRoundTrip, JsonClipsLoopWindowFollowsTheVersion) {
  Clips clips;
  for (const auto& sample : sample_messages())
    if (sample.name == "clips") clips = std::get<Clips>(sample.message.body);
  ASSERT_FALSE(clips.clips.empty());
  for (const char* field : {"loop_first_frame", "loop_last_frame", "loop_transition_s"}) {
    SCOPED_TRACE(field);
    nlohmann::json v2 = body_to_json(clips, 2);
    ASSERT_TRUE(v2.at("clips").at(1).contains(field));
    v2["clips"][1].erase(field);
    try {
      body_from_json(MessageType::clips, v2, 2);
      ADD_FAILURE() << "a version 2 entry without " << field << " was accepted";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(std::string("CLIPS.clips[1].") + field),
                std::string::npos)
          << error.what();
    }
    nlohmann::json v1 = body_to_json(clips, 1);
    ASSERT_FALSE(v1.at("clips").at(0).contains(field));
    v1["clips"][0][field] = 0;
    EXPECT_THROW(body_from_json(MessageType::clips, v1, 1), std::runtime_error);
  }
  EXPECT_THROW(body_from_json(MessageType::clips, body_to_json(clips), 0), std::runtime_error);
}

TEST(ProtocolRoundTrip, EveryStrictPayloadPrefixIsRejected) {
  // All counts and lengths precede their data and nothing is optional, so a payload cut
  // anywhere is malformed, and so is one with a byte appended.
  for (const auto& sample : sample_messages()) {
    SCOPED_TRACE(sample.name);
    const auto bytes = test::encoded(sample);
    const std::span<const std::byte> payload(bytes.data() + kHeaderSize,
                                             bytes.size() - kHeaderSize);
    const MessageType type = message_type(sample.message.body);
    for (std::size_t cut = 0; cut < payload.size(); ++cut) {
      Body body;
      const auto problem = decode_payload(type, payload.first(cut), body, sample.version);
      ASSERT_TRUE(problem) << "prefix of " << cut << " bytes accepted";
      EXPECT_EQ(problem->rfind(std::string(message_type_name(type)), 0), 0u) << *problem;
    }
    std::vector<std::byte> longer(payload.begin(), payload.end());
    longer.push_back(std::byte{0});
    Body body;
    const auto problem = decode_payload(type, longer, body, sample.version);
    ASSERT_TRUE(problem);
    EXPECT_NE(problem->find("trailing"), std::string::npos) << *problem;
  }
}

// The CLIPS sample of messages.json ("clips": a loop with a window, a clip without one).
Clips sample_clips_message() {
  for (const auto& sample : sample_messages())
    if (sample.name == "clips") return std::get<Clips>(sample.message.body);
  throw std::logic_error("no \"clips\" sample");
}

TEST(ProtocolVersions, Version1ClipsHaveNoLoopWindow) {
  const Clips clips = sample_clips_message();
  ASSERT_TRUE(clips.clips[0].loop.has_loop);
  ASSERT_NE(clips.clips[0].loop.last_frame, 0u);
  std::vector<std::byte> v1;
  std::vector<std::byte> v2;
  encode(Message{2, clips}, v1, 1);
  encode(Message{2, clips}, v2, 2);
  // 16 bytes of window per entry (SPEC.md 5.5), the rest the same bytes.
  ASSERT_EQ(v2.size(), v1.size() + 16 * clips.clips.size());

  FrameParser parser;
  parser.set_version(1);
  Message decoded{0, clips};  // storage reused: the window must still come out 0
  ASSERT_EQ(parser.parse(v1, decoded).status, ParseStatus::complete);
  Clips expected = clips;
  for (ClipInfo& clip : expected.clips) {
    clip.loop.first_frame = clip.loop.last_frame = 0;
    clip.loop.transition_s = 0.0;
  }
  EXPECT_EQ(std::get<Clips>(decoded.body), expected);

  // Each layout is refused when read as the other.
  const auto payload = [](const std::vector<std::byte>& frame) {
    return std::span<const std::byte>(frame).subspan(kHeaderSize);
  };
  Body body;
  EXPECT_TRUE(decode_payload(MessageType::clips, payload(v1), body, 2));
  EXPECT_TRUE(decode_payload(MessageType::clips, payload(v2), body, 1));
  EXPECT_FALSE(decode_payload(MessageType::clips, payload(v2), body, 2));
}

TEST(ProtocolVersions, UnknownVersionsAreRefused) {
  std::vector<std::byte> out;
  EXPECT_THROW(encode(Message{1, ListClips{}}, out, 0), EncodeError);
  EXPECT_THROW(encode(Message{1, ListClips{}}, out, kProtocolVersion + 1), EncodeError);
  EXPECT_TRUE(out.empty());
  Body body;
  const auto problem = decode_payload(MessageType::list_clips, {}, body, kProtocolVersion + 1);
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("protocol version"), std::string::npos) << *problem;
}

TEST(ProtocolVersions, FrameParserRefusesAnUnknownVersion) {
  FrameParser parser;
  parser.set_version(1);
  for (const std::uint16_t unknown : {std::uint16_t{0}, std::uint16_t{kProtocolVersion + 1}}) {
    SCOPED_TRACE(unknown);
    try {
      parser.set_version(unknown);
      ADD_FAILURE() << "set_version accepted version " << unknown;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("protocol version " + std::to_string(unknown)),
                std::string::npos)
          << error.what();
    }
    // The version set before stays in force.
    EXPECT_EQ(parser.version(), 1);
  }
  parser.set_version(kProtocolVersion);
  EXPECT_EQ(parser.version(), kProtocolVersion);
}

TEST(ProtocolVersions, LoopWindowRules) {
  const auto refusal = [](const ClipInfo& clip) -> std::string {
    std::vector<std::byte> out;
    try {
      encode(Message{2, Clips{{clip}}}, out);
    } catch (const EncodeError& e) {
      return e.what();
    }
    return "";
  };
  ClipInfo clip = sample_clips_message().clips[0];
  EXPECT_EQ(refusal(clip), "");
  ClipInfo reversed = clip;
  reversed.loop.last_frame = reversed.loop.first_frame;
  EXPECT_EQ(refusal(reversed).rfind("CLIPS.clips[0].loop_last_frame", 0), 0u) << refusal(reversed);
  ClipInfo past = clip;
  past.loop.last_frame = past.frame_count;
  EXPECT_EQ(refusal(past).rfind("CLIPS.clips[0].loop_last_frame", 0), 0u) << refusal(past);
  ClipInfo negative = clip;
  negative.loop.transition_s = -0.5;
  EXPECT_EQ(refusal(negative).rfind("CLIPS.clips[0].loop_transition_s", 0), 0u);
  ClipInfo no_loop = sample_clips_message().clips[1];
  ASSERT_FALSE(no_loop.loop.has_loop);
  no_loop.loop.first_frame = 1;
  EXPECT_EQ(refusal(no_loop).rfind("CLIPS.clips[0].has_loop", 0), 0u) << refusal(no_loop);
}

TEST(ProtocolRoundTrip, DecodeOverwritesADifferentMessageType) {
  const auto samples = sample_messages();
  Body body = samples.front().message.body;  // a HELLO
  const auto bytes = test::encoded(Message{3, TimeRequest{77}});
  const auto problem = decode_payload(MessageType::time_request,
                                      std::span<const std::byte>(bytes).subspan(kHeaderSize), body);
  ASSERT_FALSE(problem) << *problem;
  EXPECT_EQ(body, Body{TimeRequest{77}});
}

TEST(ProtocolRoundTrip, NamesOfEnums) {
  EXPECT_EQ(query_mode_name(QueryMode::loop), "loop");
  EXPECT_EQ(pose_kind_name(PoseKind::world_tips), "world_tips");
  EXPECT_EQ(dof_name(Dof::l), "l");
  EXPECT_EQ(angle_unit_name(AngleUnit::radians), "radians");
  EXPECT_EQ(rig_command_name(RigCommand::estop), "estop");
  EXPECT_EQ(rig_state_name(RigState::fault), "fault");
  EXPECT_EQ(values_per_bone(PoseKind::dof_values, 3, true), 6u);
  EXPECT_EQ(values_per_bone(PoseKind::local_quaternions, 3, false), 4u);
  EXPECT_EQ(values_per_bone(PoseKind::world_transforms, 0, true), 14u);
  EXPECT_EQ(values_per_bone(PoseKind::world_tips, 6, false), 3u);
}

}  // namespace
}  // namespace mocap::protocol

namespace mocap::protocol {
namespace {

template <class T>
bool body_is(MessageType type) {
  return std::holds_alternative<T>(make_body(type));
}

TEST(ProtocolRoundTrip, EachTypeCodeMapsToItsStruct) {
  EXPECT_TRUE(body_is<Hello>(MessageType::hello));
  EXPECT_TRUE(body_is<Welcome>(MessageType::welcome));
  EXPECT_TRUE(body_is<Error>(MessageType::error));
  EXPECT_TRUE(body_is<ListClips>(MessageType::list_clips));
  EXPECT_TRUE(body_is<Clips>(MessageType::clips));
  EXPECT_TRUE(body_is<GetSkeleton>(MessageType::get_skeleton));
  EXPECT_TRUE(body_is<Skeleton>(MessageType::skeleton));
  EXPECT_TRUE(body_is<Query>(MessageType::query));
  EXPECT_TRUE(body_is<Poses>(MessageType::poses));
  EXPECT_TRUE(body_is<Subscribe>(MessageType::subscribe));
  EXPECT_TRUE(body_is<Subscribed>(MessageType::subscribed));
  EXPECT_TRUE(body_is<Pose>(MessageType::pose));
  EXPECT_TRUE(body_is<Unsubscribe>(MessageType::unsubscribe));
  EXPECT_TRUE(body_is<Unsubscribed>(MessageType::unsubscribed));
  EXPECT_TRUE(body_is<TimeRequest>(MessageType::time_request));
  EXPECT_TRUE(body_is<TimeReply>(MessageType::time_reply));
  EXPECT_TRUE(body_is<StatsRequest>(MessageType::stats_request));
  EXPECT_TRUE(body_is<StatsReply>(MessageType::stats_reply));
  EXPECT_TRUE(body_is<Reload>(MessageType::reload));
  EXPECT_TRUE(body_is<Reloaded>(MessageType::reloaded));
  EXPECT_TRUE(body_is<RigControl>(MessageType::rig_control));
  EXPECT_TRUE(body_is<RigStatus>(MessageType::rig_status));
  EXPECT_TRUE(body_is<RigPlayback>(MessageType::rig_playback));
  EXPECT_EQ(static_cast<std::uint16_t>(MessageType::time_request), 0x0040);
  EXPECT_EQ(message_type_name(MessageType::time_request), "TIME");
  EXPECT_EQ(message_type_name(MessageType::stats_request), "STATS");
}

}  // namespace
}  // namespace mocap::protocol
