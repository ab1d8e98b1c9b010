#include "vectors.hpp"

#include <bit>
#include <cstring>
#include <limits>
#include <optional>
#include <string>

#include "message_json.hpp"
#include "mocap/protocol/encode.hpp"
#include "sample_messages.hpp"

namespace mocap::protocol {
namespace {

using nlohmann::json;

// Hand-assembled payload bytes, independent of the encoder, for frames it refuses to write.
class Bytes {
 public:
  Bytes& u8(std::uint8_t v) { return raw_le(v); }
  Bytes& u16(std::uint16_t v) { return raw_le(v); }
  Bytes& u32(std::uint32_t v) { return raw_le(v); }
  Bytes& i32(std::int32_t v) { return raw_le(static_cast<std::uint32_t>(v)); }
  Bytes& u64(std::uint64_t v) { return raw_le(v); }
  Bytes& f64(double v) { return raw_le(std::bit_cast<std::uint64_t>(v)); }
  Bytes& str(std::string_view s) {
    u16(static_cast<std::uint16_t>(s.size()));
    for (char c : s) bytes_.push_back(static_cast<std::byte>(c));
    return *this;
  }
  const std::vector<std::byte>& bytes() const { return bytes_; }

 private:
  template <class T>
  Bytes& raw_le(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      bytes_.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFF));
    }
    return *this;
  }
  std::vector<std::byte> bytes_;
};

std::vector<std::byte> frame(MessageType type, const Bytes& payload, std::uint32_t request_id = 1,
                             std::uint16_t flags = 0,
                             std::optional<std::uint32_t> declared_size = std::nullopt,
                             std::optional<std::uint16_t> type_code = std::nullopt) {
  Bytes header;
  header.u8('M').u8('C').u8('A').u8('P');
  header.u32(declared_size.value_or(static_cast<std::uint32_t>(payload.bytes().size())));
  header.u16(type_code.value_or(static_cast<std::uint16_t>(type)));
  header.u16(flags).u32(request_id);
  std::vector<std::byte> out = header.bytes();
  out.insert(out.end(), payload.bytes().begin(), payload.bytes().end());
  return out;
}

json expect_bad(ErrorCode code, bool recoverable, std::size_t consumed, std::string field = "") {
  return {{"status", "bad"},
          {"error", error_code_name(code)},
          {"code", static_cast<std::uint16_t>(code)},
          {"recoverable", recoverable},
          {"consumed", consumed},
          {"field", field}};
}

json expect_need_more(std::size_t consumed) {
  return {{"status", "need_more"}, {"error", "none"},      {"code", 0},
          {"recoverable", false},  {"consumed", consumed}, {"field", ""}};
}

json negative(std::string name, std::string description, const std::vector<std::byte>& bytes,
              json expect) {
  return {{"name", std::move(name)},
          {"description", std::move(description)},
          {"hex", to_hex(bytes)},
          {"expect", std::move(expect)}};
}

json malformed(std::string name, std::string description, MessageType type, const Bytes& payload,
               std::string field) {
  const auto bytes = frame(type, payload);
  return negative(std::move(name), std::move(description), bytes,
                  expect_bad(ErrorCode::malformed_payload, true, bytes.size(), std::move(field)));
}

// Framing errors: the header is incomplete, not ours, too large, or names what we cannot read.
void add_framing_vectors(json& vectors) {
  const auto hello = frame(MessageType::hello, Bytes().u16(1).u16(1).str("x"));
  vectors.push_back(negative("truncated_header", "10 of the 16 header bytes",
                             {hello.begin(), hello.begin() + 10}, expect_need_more(10)));
  vectors.push_back(negative("truncated_payload", "HELLO missing its last payload byte",
                             {hello.begin(), hello.end() - 1}, expect_need_more(hello.size() - 1)));

  std::vector<std::byte> http;
  for (char c : std::string_view("GET / HTTP/1.1\r\n")) http.push_back(static_cast<std::byte>(c));
  vectors.push_back(negative("bad_magic_http", "an HTTP client: refused at the first byte", http,
                             expect_bad(ErrorCode::bad_magic, false, 1)));
  auto late = hello;
  late[3] = std::byte{'X'};
  vectors.push_back(negative("bad_magic_last_byte", "\"MCAX\": refused at the fourth byte", late,
                             expect_bad(ErrorCode::bad_magic, false, 4)));
  vectors.push_back(negative("oversized",
                             "payload_size 16 MiB + 1: refused once the header is complete",
                             frame(MessageType::hello, Bytes(), 1, 0, kMaxPayloadSize + 1),
                             expect_bad(ErrorCode::frame_too_large, false, 16)));

  vectors.push_back(
      negative("unknown_type", "type 0x7777 with a 4-byte payload: skipped, stream continues",
               frame(MessageType::hello, Bytes().u32(0xDEADBEEF), 9, 0, std::nullopt, 0x7777),
               expect_bad(ErrorCode::unknown_type, true, 20)));
  vectors.push_back(negative("bad_flags", "LIST_CLIPS with header flags 0x0001: skipped",
                             frame(MessageType::list_clips, Bytes(), 2, 1),
                             expect_bad(ErrorCode::bad_flags, true, 16)));
}

// Malformed HELLO, TIME and ERROR payloads, and the string encoding they share.
void add_malformed_basic_vectors(json& vectors) {
  vectors.push_back(malformed("hello_no_versions", "HELLO offering no version", MessageType::hello,
                              Bytes().u16(0).str(""), "HELLO.version_count"));
  vectors.push_back(malformed("hello_version_zero", "HELLO offering version 0", MessageType::hello,
                              Bytes().u16(1).u16(0).str(""), "HELLO.versions[0]"));
  vectors.push_back(malformed("string_past_payload", "client_name length 10 with 2 bytes present",
                              MessageType::hello, Bytes().u16(1).u16(1).u16(10).u8('a').u8('b'),
                              "HELLO.client_name"));
  vectors.push_back(malformed("bad_utf8", "client_name holding byte 0xff", MessageType::hello,
                              Bytes().u16(1).u16(1).u16(1).u8(0xFF), "HELLO.client_name"));
  vectors.push_back(malformed("trailing_bytes", "TIME with one extra byte",
                              MessageType::time_request, Bytes().u64(5).u8(0), "TIME"));
  vectors.push_back(malformed("error_code_zero", "ERROR with code 0", MessageType::error,
                              Bytes().u16(0).u16(0).str(""), "ERROR.code"));
}

// Malformed CLIPS and SKELETON payloads.
void add_malformed_clip_vectors(json& vectors) {
  vectors.push_back(malformed("clips_count_too_big", "clip_count 1000 in a 4-byte payload",
                              MessageType::clips, Bytes().u32(1000), "CLIPS.clip_count"));
  vectors.push_back(malformed("clips_negative_fps", "a clip with fps -120", MessageType::clips,
                              Bytes()
                                  .u32(1)
                                  .str("run")
                                  .f64(1.0)
                                  .f64(-120.0)
                                  .u32(121)
                                  .u8(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .u32(0)
                                  .u32(0)
                                  .f64(0),
                              "CLIPS.clips[0].fps"));
  vectors.push_back(malformed("clips_bool_two", "has_loop = 2", MessageType::clips,
                              Bytes()
                                  .u32(1)
                                  .str("run")
                                  .f64(1.0)
                                  .f64(120.0)
                                  .u32(121)
                                  .u8(2)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .u32(0)
                                  .u32(0)
                                  .f64(0),
                              "CLIPS.clips[0].has_loop"));
  vectors.push_back(malformed("clips_loop_window_past_the_clip",
                              "a loop window whose last frame 121 is past the clip's 121 frames",
                              MessageType::clips,
                              Bytes()
                                  .u32(1)
                                  .str("run")
                                  .f64(1.0)
                                  .f64(120.0)
                                  .u32(121)
                                  .u8(1)
                                  .f64(0.5)
                                  .f64(0)
                                  .f64(0)
                                  .f64(10)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .u32(61)
                                  .u32(121)
                                  .f64(0),
                              "CLIPS.clips[0].loop_last_frame"));
  vectors.push_back(malformed("clips_version_1_entry", "a version 1 clip entry (no loop window)",
                              MessageType::clips,
                              Bytes()
                                  .u32(1)
                                  .str("run")
                                  .f64(1.0)
                                  .f64(120.0)
                                  .u32(121)
                                  .u8(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0),
                              "CLIPS.clip_count"));
  vectors.push_back(malformed("skeleton_bad_axis_order", "a root with axis order \"XXZ\"",
                              MessageType::skeleton,
                              Bytes()
                                  .str("run")
                                  .str("s")
                                  .f64(1.0)
                                  .u8(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .u16(1)
                                  .str("root")
                                  .i32(-1)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .f64(0)
                                  .u8('X')
                                  .u8('X')
                                  .u8('Z')
                                  .u8(0)
                                  .u8(0),
                              "SKELETON.bones[0].axis_order"));
}

// Malformed QUERY, SUBSCRIBE, POSES and POSE payloads.
void add_malformed_pose_vectors(json& vectors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  vectors.push_back(malformed("query_bad_mode", "mode 3", MessageType::query,
                              Bytes().str("run").u8(3).u8(0).u8(0).u16(0).u32(1).f64(0.0),
                              "QUERY.mode"));
  vectors.push_back(malformed("query_nan_time", "a NaN time", MessageType::query,
                              Bytes().str("run").u8(1).u8(0).u8(0).u16(0).u32(1).f64(nan),
                              "QUERY.times[0]"));
  vectors.push_back(malformed("query_no_times", "time_count 0", MessageType::query,
                              Bytes().str("run").u8(1).u8(0).u8(0).u16(0).u32(0),
                              "QUERY.time_count"));
  vectors.push_back(malformed(
      "query_duplicate_bone", "bone 3 listed twice", MessageType::query,
      Bytes().str("run").u8(1).u8(0).u8(0).u16(2).u16(3).u16(3).u32(1).f64(0.0), "QUERY.bones"));
  vectors.push_back(malformed(
      "subscribe_zero_rate", "rate_hz 0", MessageType::subscribe,
      Bytes().str("run").u8(2).u8(0).u8(0).f64(0.0).f64(0.0).f64(1.0).u16(0), "SUBSCRIBE.rate_hz"));
  vectors.push_back(malformed(
      "subscribe_unknown_flag", "flags 0x08", MessageType::subscribe,
      Bytes().str("run").u8(2).u8(0).u8(8).f64(60.0).f64(0.0).f64(1.0).u16(0), "SUBSCRIBE.flags"));
  vectors.push_back(
      malformed("poses_wrong_values_per_bone", "world_tips bone with 4 values", MessageType::poses,
                Bytes().u8(3).u8(0).u16(1).u16(0).u8(4).u32(1).f64(0).f64(0).f64(0).f64(0).f64(0),
                "POSES.values_per_bone[0]"));
  vectors.push_back(malformed("pose_value_count_mismatch", "value_count 2 for a 3-value layout",
                              MessageType::pose,
                              Bytes()
                                  .u32(1)
                                  .u64(0)
                                  .u64(0)
                                  .f64(0.0)
                                  .u32(0)
                                  .u8(3)
                                  .u8(0)
                                  .u16(1)
                                  .u16(0)
                                  .u8(3)
                                  .u32(2)
                                  .f64(0)
                                  .f64(0),
                              "POSE.value_count"));
}

// Malformed TIME_REPLY, STATS_REPLY and rig payloads.
void add_malformed_reply_and_rig_vectors(json& vectors) {
  vectors.push_back(malformed("time_reply_backwards", "server_send_ns before server_receive_ns",
                              MessageType::time_reply, Bytes().u64(1).u64(10).u64(9),
                              "TIME_REPLY.server_send_ns"));
  vectors.push_back(malformed("stats_duplicate_key", "key \"a\" twice", MessageType::stats_reply,
                              Bytes().u32(2).str("a").u8(0).u64(1).str("a").u8(0).u64(2),
                              "STATS_REPLY.entries"));
  vectors.push_back(malformed("rig_control_bad_command", "command 9", MessageType::rig_control,
                              Bytes().str("t").u8(9).f64(0.0), "RIG_CONTROL.command"));
  vectors.push_back(malformed("rig_playback_empty_clip", "clip \"\"", MessageType::rig_playback,
                              Bytes().str("t").str("").u8(0).f64(1.0).u8(1), "RIG_PLAYBACK.clip"));
  vectors.push_back(malformed("rig_playback_bad_mode", "mode 3", MessageType::rig_playback,
                              Bytes().str("t").str("run").u8(3).f64(1.0).u8(1),
                              "RIG_PLAYBACK.mode"));
  vectors.push_back(malformed("rig_playback_zero_speed", "speed 0", MessageType::rig_playback,
                              Bytes().str("t").str("run").u8(0).f64(0.0).u8(1),
                              "RIG_PLAYBACK.speed"));
  vectors.push_back(malformed("rig_playback_bad_loop", "loop byte 2", MessageType::rig_playback,
                              Bytes().str("t").str("run").u8(0).f64(1.0).u8(2),
                              "RIG_PLAYBACK.loop"));
}

}  // namespace

json make_message_vectors() {
  json vectors = json::array();
  for (const auto& sample : sample_messages()) {
    std::vector<std::byte> bytes;
    encode(sample.message, bytes, sample.version);
    const MessageType type = message_type(sample.message.body);
    json vector = {{"name", sample.name},
                   {"type", message_type_name(type)},
                   {"type_code", static_cast<std::uint16_t>(type)},
                   {"request_id", sample.message.request_id},
                   {"hex", to_hex(bytes)},
                   {"fields", body_to_json(sample.message.body, sample.version)}};
    // Only vectors of an older layout name their version; the others are protocol_version's.
    if (sample.version != kProtocolVersion) vector["version"] = sample.version;
    vectors.push_back(std::move(vector));
  }
  return {{"protocol_version", kProtocolVersion}, {"vectors", vectors}};
}

json make_negative_vectors() {
  json vectors = json::array();
  add_framing_vectors(vectors);
  add_malformed_basic_vectors(vectors);
  add_malformed_clip_vectors(vectors);
  add_malformed_pose_vectors(vectors);
  add_malformed_reply_and_rig_vectors(vectors);
  return {{"protocol_version", kProtocolVersion}, {"vectors", vectors}};
}

}  // namespace mocap::protocol
