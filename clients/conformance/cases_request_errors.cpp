// Cases for the request error codes of SPEC.md section 6 that any client can provoke, and the
// payload validation rules of section 3 (malformed_payload names the field).
//
// Not provokable generically, so not checked: resource_exhausted (limits are the server's
// choice and not advertised), internal (a server bug), rig_unavailable (needs rig-control and
// the token), unauthorized without --token (whether auth is on is not advertised).

#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;
using protocol::PoseKind;
using protocol::QueryMode;

constexpr std::size_t kHeader = protocol::kHeaderSize;

void put_f64(std::vector<std::byte>& frame, std::size_t offset, double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  for (int i = 0; i < 8; ++i)
    frame[offset + static_cast<std::size_t>(i)] = static_cast<std::byte>(bits >> (8 * i));
}

// Sends `frame` (request id `id`) and expects ERROR `code` whose text names `field`.
void expect_refusal(Connection& connection, std::uint32_t id, const std::vector<std::byte>& frame,
                    ErrorCode code, MessageType type, std::string_view field,
                    const std::string& what) {
  connection.send_bytes(frame);
  require_error(connection.reply_to(id, what), id, code, code_of(type), field, what);
  require_alive(connection, what);
}

protocol::Query base_query(const protocol::ClipInfo& clip) {
  return {clip.name, QueryMode::raw, PoseKind::world_tips, false, {0, 1}, {0.0}};
}

protocol::Subscribe base_subscribe(const protocol::ClipInfo& clip) {
  return {clip.name, QueryMode::raw, PoseKind::world_tips, false, true, 30.0, 0.0, 1.0, {0, 1}};
}

void unknown_clip_case(Context& context) {
  Connection connection = context.session();
  const std::string missing = context.missing_clip_name();
  for (protocol::Body& body : requests_naming(context, missing)) {
    const MessageType type = protocol::message_type(body);
    const std::string name(protocol::message_type_name(type));
    const std::uint32_t id = connection.send(std::move(body));
    require_error(connection.reply_to(id, name + " of a missing clip"), id, ErrorCode::unknown_clip,
                  code_of(type), "", name + " naming no listed clip (SPEC 6)");
  }
  require_alive(connection, "unknown_clip");
}

// QUERY.mode / .kind outside the enum, NaN and infinite times, repeated bones: all are payload
// validation failures (SPEC 3, 4.1; vectors query_bad_mode, query_nan_time, query_duplicate_bone).
void bad_query_fields_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  const std::size_t c = clip.name.size();
  const auto frame_with = [&](std::uint32_t id, auto patch) {
    auto frame = Connection::encode(id, base_query(clip));
    patch(frame);
    return frame;
  };
  struct Patch {
    const char* what;
    const char* field;
    std::function<void(std::vector<std::byte>&)> apply;
  };
  const std::size_t times_at = kHeader + 11 + c + 2 * 2;
  const std::vector<Patch> patches{
      {"mode 7", "QUERY.mode", [&](auto& f) { f[kHeader + 2 + c] = std::byte{7}; }},
      {"kind 9", "QUERY.kind", [&](auto& f) { f[kHeader + 3 + c] = std::byte{9}; }},
      {"flags 0x80", "QUERY.flags", [&](auto& f) { f[kHeader + 4 + c] = std::byte{0x80}; }},
      {"time NaN", "QUERY.times[0]",
       [&](auto& f) { put_f64(f, times_at, std::numeric_limits<double>::quiet_NaN()); }},
      {"time +inf", "QUERY.times[0]",
       [&](auto& f) { put_f64(f, times_at, std::numeric_limits<double>::infinity()); }},
      {"bones [0, 0]", "QUERY.bones", [&](auto& f) { f[kHeader + 9 + c] = std::byte{0}; }},
  };
  for (const Patch& patch : patches) {
    const std::uint32_t id = connection.next_id();
    expect_refusal(connection, id, frame_with(id, patch.apply), ErrorCode::malformed_payload,
                   MessageType::query, patch.field,
                   std::string("QUERY with ") + patch.what + " (SPEC 3)");
  }
}

void bad_subscribe_fields_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  const std::size_t c = clip.name.size();
  struct Patch {
    const char* what;
    const char* field;
    std::function<void(std::vector<std::byte>&)> apply;
  };
  const std::vector<Patch> patches{
      {"rate 0", "SUBSCRIBE.rate_hz", [&](auto& f) { put_f64(f, kHeader + 5 + c, 0.0); }},
      {"rate -5", "SUBSCRIBE.rate_hz", [&](auto& f) { put_f64(f, kHeader + 5 + c, -5.0); }},
      {"rate NaN", "SUBSCRIBE.rate_hz",
       [&](auto& f) { put_f64(f, kHeader + 5 + c, std::numeric_limits<double>::quiet_NaN()); }},
      {"start_time NaN", "SUBSCRIBE.start_time",
       [&](auto& f) { put_f64(f, kHeader + 13 + c, std::numeric_limits<double>::quiet_NaN()); }},
      {"mode 3", "SUBSCRIBE.mode", [&](auto& f) { f[kHeader + 2 + c] = std::byte{3}; }},
      {"kind 4", "SUBSCRIBE.kind", [&](auto& f) { f[kHeader + 3 + c] = std::byte{4}; }},
      {"flags 0x08", "SUBSCRIBE.flags", [&](auto& f) { f[kHeader + 4 + c] = std::byte{0x08}; }},
      {"bones [0, 0]", "SUBSCRIBE.bones", [&](auto& f) { f[kHeader + 33 + c] = std::byte{0}; }},
  };
  for (const Patch& patch : patches) {
    const std::uint32_t id = connection.next_id();
    auto frame = Connection::encode(id, base_subscribe(clip));
    patch.apply(frame);
    expect_refusal(connection, id, frame, ErrorCode::malformed_payload, MessageType::subscribe,
                   patch.field, std::string("SUBSCRIBE with ") + patch.what + " (SPEC 3, 5.10)");
  }
}

void bad_bone_case(Context& context) {
  const auto& clip = context.any_clip();
  const auto bone_count = static_cast<std::uint16_t>(context.skeleton(clip.name).bones.size());
  Connection connection = context.session();
  for (const std::uint16_t bad : {bone_count, std::uint16_t{0xffff}}) {
    if (context.has_capability("query")) {
      protocol::Query query = base_query(clip);
      query.bones = {0, bad};
      const std::uint32_t id = connection.send(query);
      require_error(connection.reply_to(id, "QUERY with bone " + std::to_string(bad)), id,
                    ErrorCode::invalid_argument, code_of(MessageType::query), "",
                    "QUERY.bones[1] = " + std::to_string(bad) + " beyond the skeleton's " +
                        std::to_string(bone_count) + " bones (SPEC 5.8)");
    }
    if (context.has_capability("subscribe")) {
      protocol::Subscribe subscribe = base_subscribe(clip);
      subscribe.bones = {bad};
      const std::uint32_t id = connection.send(subscribe);
      require_error(
          connection.reply_to(id, "SUBSCRIBE with bone " + std::to_string(bad)), id,
          ErrorCode::invalid_argument, code_of(MessageType::subscribe), "",
          "SUBSCRIBE.bones[0] = " + std::to_string(bad) + " beyond the skeleton (SPEC 6)");
    }
  }
  require_alive(connection, "bad bone indices");
}

void loop_unsupported_case(Context& context) {
  require_capability(context, "query");
  const protocol::ClipInfo* without = nullptr;
  for (const auto& clip : context.clips())
    if (!clip.loop.has_loop) without = &clip;
  if (!without) throw CaseSkipped("every listed clip has a loop");
  Connection connection = context.session();
  protocol::Query query = base_query(*without);
  query.mode = QueryMode::loop;
  const std::uint32_t id = connection.send(query);
  require_error(connection.reply_to(id, "QUERY loop"), id, ErrorCode::unsupported,
                code_of(MessageType::query), "",
                "QUERY mode loop on clip \"" + without->name + "\" without a loop (SPEC 5.8)");
}

void rate_too_high_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  protocol::Subscribe subscribe = base_subscribe(clip);
  subscribe.rate_hz = 1e7;  // "any value; the server may adjust it" (SPEC 5.10)
  const std::uint32_t id = connection.send(subscribe);
  const protocol::Message reply = connection.reply_to(id, "SUBSCRIBE at 1e7 Hz");
  const auto& subscribed =
      require_body<protocol::Subscribed>(reply,
                                         "SUBSCRIBE at 1e7 Hz must be accepted (rate "
                                         "adjusted, SPEC 5.10, 5.11)");
  require(subscribed.rate_hz > 0 && subscribed.rate_hz <= 1e7,
          "SUBSCRIBED.rate_hz " + std::to_string(subscribed.rate_hz) + " not in (0, requested]");
  // The stream must keep to the rate SUBSCRIBED reported.
  const auto window = Millis(500);
  const auto start = std::chrono::steady_clock::now();
  std::size_t frames = 0;
  while (std::chrono::steady_clock::now() - start < window) {
    auto message = connection.receive(Millis(50));
    if (message && std::holds_alternative<protocol::Pose>(message->body)) ++frames;
    require(!connection.eof(), "the server closed a 1e7 Hz subscription's connection");
  }
  const double allowed = subscribed.rate_hz * 0.5 * 1.2 + 10;
  require(static_cast<double>(frames) <= allowed,
          std::to_string(frames) + " frames in 0.5 s, more than SUBSCRIBED.rate_hz " +
              std::to_string(subscribed.rate_hz) + " allows");
  const std::uint32_t unsubscribe =
      connection.send(protocol::Unsubscribe{subscribed.subscription_id});
  require_body<protocol::Unsubscribed>(connection.reply_to(unsubscribe, "UNSUBSCRIBE"),
                                       "UNSUBSCRIBE answered with");
}

void unknown_subscription_case(Context& context) {
  require_capability(context, "subscribe");
  Connection connection = context.session();
  const std::uint32_t id = connection.send(protocol::Unsubscribe{0x7fffffffu});
  require_error(connection.reply_to(id, "UNSUBSCRIBE of an unknown id"), id,
                ErrorCode::unknown_subscription, code_of(MessageType::unsubscribe), "",
                "UNSUBSCRIBE of a subscription that does not exist (SPEC 5.13)");
  const std::uint32_t zero = connection.next_id();
  auto frame = Connection::encode(zero, protocol::Unsubscribe{1});
  frame[kHeader] = std::byte{0};  // subscription_id 0 is not a valid id
  expect_refusal(connection, zero, frame, ErrorCode::malformed_payload, MessageType::unsubscribe,
                 "UNSUBSCRIBE.subscription_id", "UNSUBSCRIBE of subscription 0 (SPEC 5.13)");
}

// Reserved messages: a server without the capability answers unsupported (SPEC 4).
void reserved_messages_case(Context& context) {
  Connection connection = context.session();
  bool checked = false;
  if (!context.has_capability("rig-control")) {
    const std::uint32_t id =
        connection.send(protocol::RigControl{"x", protocol::RigCommand::estop, 0.0});
    require_error(connection.reply_to(id, "RIG_CONTROL"), id, ErrorCode::unsupported,
                  code_of(MessageType::rig_control), "",
                  "RIG_CONTROL without capability rig-control (SPEC 4)");
    checked = true;
  }
  if (!context.has_capability("reload")) {
    const std::uint32_t id = connection.send(protocol::Reload{"x"});
    require_error(connection.reply_to(id, "RELOAD"), id, ErrorCode::unsupported,
                  code_of(MessageType::reload), "", "RELOAD without capability reload (SPEC 4)");
    checked = true;
  }
  if (!context.has_capability("rig-playback")) {
    // SPEC 5.23: a server without rig-playback answers unknown_type or unsupported.
    const std::uint32_t id = connection.send(
        protocol::RigPlayback{"x", context.missing_clip_name(), QueryMode::raw, 1.0, true});
    const protocol::Message reply = connection.reply_to(id, "RIG_PLAYBACK");
    const auto* error = std::get_if<protocol::Error>(&reply.body);
    const ErrorCode code = error != nullptr && error->code == ErrorCode::unknown_type
                               ? ErrorCode::unknown_type
                               : ErrorCode::unsupported;
    require_error(reply, id, code, code_of(MessageType::rig_playback), "",
                  "RIG_PLAYBACK without capability rig-playback (SPEC 5.23: unknown_type or "
                  "unsupported)");
    checked = true;
  }
  if (!checked) throw CaseSkipped("the server offers reload, rig-control and rig-playback");
}

void control_auth_case(Context& context) {
  if (!context.options().token) throw CaseSkipped("no --token given");
  const std::string& token = *context.options().token;
  Connection connection = context.session();
  bool checked = false;
  if (context.has_capability("reload")) {
    const std::uint32_t wrong = connection.send(protocol::Reload{token + "-wrong"});
    require_error(connection.reply_to(wrong, "RELOAD with a wrong token"), wrong,
                  ErrorCode::unauthorized, code_of(MessageType::reload), "",
                  "RELOAD with a wrong token (SPEC 5.19)");
    const std::uint32_t empty = connection.send(protocol::Reload{""});
    require_error(connection.reply_to(empty, "RELOAD without a token"), empty,
                  ErrorCode::unauthorized, code_of(MessageType::reload), "",
                  "RELOAD without a token (SPEC 5.19)");
    const std::uint32_t right = connection.send(protocol::Reload{token});
    const protocol::Message reply = connection.reply_to(right, "RELOAD with the token");
    if (const auto* error = std::get_if<protocol::Error>(&reply.body))
      require(error->code != ErrorCode::unauthorized,
              "RELOAD with the --token value refused: " + describe(reply));
    else
      require_body<protocol::Reloaded>(reply, "RELOAD answered with");
    checked = true;
  }
  if (context.has_capability("rig-control")) {
    const std::uint32_t wrong =
        connection.send(protocol::RigControl{token + "-wrong", protocol::RigCommand::disarm, 0.0});
    require_error(connection.reply_to(wrong, "RIG_CONTROL with a wrong token"), wrong,
                  ErrorCode::unauthorized, code_of(MessageType::rig_control), "",
                  "RIG_CONTROL with a wrong token (SPEC 5.21)");
    checked = true;
  }
  if (!checked) throw CaseSkipped("the server offers neither reload nor rig-control");
}

}  // namespace

std::vector<Case> request_error_cases() {
  return {
      {"unknown_clip", "GET_SKELETON / QUERY / SUBSCRIBE of a missing clip: unknown_clip",
       unknown_clip_case},
      {"bad_query_fields",
       "QUERY bad mode, kind, flags, NaN/inf time, repeated bone: "
       "malformed_payload naming the field",
       bad_query_fields_case},
      {"bad_subscribe_fields",
       "SUBSCRIBE rate 0/negative/NaN, bad enums, repeated bone: "
       "malformed_payload naming the field",
       bad_subscribe_fields_case},
      {"bad_bone", "bone index beyond the skeleton: invalid_argument", bad_bone_case},
      {"loop_unsupported", "loop mode on a clip without a loop: unsupported",
       loop_unsupported_case},
      {"rate_too_high", "SUBSCRIBE at 1e7 Hz is accepted at an adjusted rate and kept to it",
       rate_too_high_case},
      {"unknown_subscription",
       "UNSUBSCRIBE of an unknown id: unknown_subscription; id 0: "
       "malformed_payload",
       unknown_subscription_case},
      {"reserved_messages",
       "RELOAD / RIG_CONTROL / RIG_PLAYBACK without their capability: unsupported "
       "(RIG_PLAYBACK: or unknown_type)",
       reserved_messages_case},
      {"control_auth", "RELOAD / RIG_CONTROL with a wrong or no token: unauthorized (--token)",
       control_auth_case},
  };
}

}  // namespace mocap::conformance
