// Cases for RIG_PLAYBACK (SPEC 5.23), behind capability `rig-playback`: a valid selection is
// answered RIG_STATUS `select` with the rig state unchanged, and every invalid field gets the
// ERROR code SPEC names with a text naming the field; and the client deadman of RIG_CONTROL
// (SPEC 5.21).
//
// Selecting changes what the rig plays for every client, but never arms or starts it: the
// cases only select while the rig is not playing (a playing rig refuses, and the cases skip),
// and afterwards put back the selection STATS reported (mocapd's rig.clip / rig.mode /
// rig.speed / rig.loop keys) when the server reports one.
//
// rig_deadman (SPEC 5.21) arms and plays the rig, so it runs only with --allow-motion, and
// disarms it again at the end.

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <thread>
#include <tuple>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;
using protocol::QueryMode;

// At most this many clips are tried when looking for ones the rig can play.
constexpr std::size_t kMaxProbedClips = 16;
// Far above any speed a server can mean to allow (SPEC: above the server's limit).
constexpr double kAbsurdSpeed = 1e9;

std::string token_of(const Context& context) { return context.options().token.value_or(""); }

std::string describe_choice(const std::string& clip, QueryMode mode, double speed, bool loop) {
  return "RIG_PLAYBACK clip \"" + clip + "\" " + std::string(protocol::query_mode_name(mode)) +
         " speed " + std::to_string(speed) + (loop ? " loop" : " once");
}

// A RIG_PLAYBACK payload written by hand, so any field can hold a value the encoder refuses.
std::vector<std::byte> playback_payload(const std::string& token, const std::string& clip,
                                        std::uint8_t mode, double speed, std::uint8_t loop) {
  std::vector<std::byte> out;
  const auto put_str = [&](const std::string& text) {
    out.push_back(static_cast<std::byte>(text.size() & 0xff));
    out.push_back(static_cast<std::byte>(text.size() >> 8));
    for (const char ch : text) out.push_back(static_cast<std::byte>(ch));
  };
  put_str(token);
  put_str(clip);
  out.push_back(static_cast<std::byte>(mode));
  std::uint64_t bits = 0;
  std::memcpy(&bits, &speed, sizeof bits);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::byte>(bits >> (8 * i)));
  out.push_back(static_cast<std::byte>(loop));
  return out;
}

struct Selection {
  std::string clip;
  QueryMode mode = QueryMode::raw;
  double speed = 1.0;
  bool loop = true;
};

// The selection STATS reports (mocapd's keys; not part of SPEC), if all four keys are there.
std::optional<Selection> reported_selection(Connection& connection) {
  const std::uint32_t id = connection.send(protocol::StatsRequest{});
  const protocol::Message reply = connection.reply_to(id, "STATS");
  const auto& stats = require_body<protocol::StatsReply>(reply, "STATS answered with");
  std::map<std::string, std::string> keys;
  for (const auto& entry : stats.entries)
    keys[entry.key] = std::holds_alternative<std::uint64_t>(entry.value)
                          ? std::to_string(std::get<std::uint64_t>(entry.value))
                          : std::get<std::string>(entry.value);
  for (const char* key : {"rig.clip", "rig.mode", "rig.speed", "rig.loop"})
    if (!keys.contains(key)) return std::nullopt;
  Selection selection;
  selection.clip = keys["rig.clip"];
  const std::string& mode = keys["rig.mode"];
  if (mode == "raw")
    selection.mode = QueryMode::raw;
  else if (mode == "fit")
    selection.mode = QueryMode::fit;
  else if (mode == "loop")
    selection.mode = QueryMode::loop;
  else
    return std::nullopt;
  char* end = nullptr;
  selection.speed = std::strtod(keys["rig.speed"].c_str(), &end);
  if (end == keys["rig.speed"].c_str() || !(selection.speed > 0)) return std::nullopt;
  selection.loop = keys["rig.loop"] != "0";
  return selection;
}

// Selects and returns the answer.
protocol::Message select(Connection& connection, const std::string& token, const std::string& clip,
                         QueryMode mode, double speed, bool loop) {
  const std::uint32_t id = connection.send(protocol::RigPlayback{token, clip, mode, speed, loop});
  return connection.reply_to(id, describe_choice(clip, mode, speed, loop));
}

// A session, the rig state and the clips the rig can play (raw, speed 1, loop), found by
// selecting each listed clip: the first ones answered RIG_STATUS select. A clip the rig cannot
// play must be refused with invalid_argument naming RIG_PLAYBACK.clip (SPEC 5.23).
struct RigSession {
  Connection connection;
  std::string token;
  protocol::RigState state{};
  std::vector<protocol::ClipInfo> playable;
  std::optional<Selection> original;
};

// `answer` to a valid selection must be RIG_STATUS select carrying `state` (selecting does not
// change the rig state); `state` is set on the first answer.
void require_selected(const protocol::Message& answer, std::optional<protocol::RigState>& state,
                      const std::string& what) {
  const auto& status = require_body<protocol::RigStatus>(
      answer, what + " must be answered with RIG_STATUS (SPEC 5.23)");
  require(status.command == protocol::RigCommand::select,
          what + ": RIG_STATUS.command is " +
              std::string(protocol::rig_command_name(status.command)) +
              ", expected select (SPEC 5.22, 5.23)");
  require(status.state != protocol::RigState::running,
          what + ": accepted while the rig is running (SPEC 5.23: rig_unavailable)");
  if (!state) state = status.state;
  require(status.state == *state, what + ": RIG_STATUS.state is " +
                                      std::string(protocol::rig_state_name(status.state)) +
                                      ", was " + std::string(protocol::rig_state_name(*state)) +
                                      " (SPEC 5.23: selecting does not change it)");
}

RigSession open_rig_session(Context& context) {
  require_capability(context, "rig-playback");
  RigSession rig{context.session(), token_of(context), {}, {}, {}};
  rig.original = reported_selection(rig.connection);
  std::optional<protocol::RigState> state;
  const auto& clips = context.clips();
  for (std::size_t i = 0; i < clips.size() && i < kMaxProbedClips; ++i) {
    const protocol::ClipInfo& clip = clips[i];
    const std::string what = describe_choice(clip.name, QueryMode::raw, 1.0, true);
    const protocol::Message answer =
        select(rig.connection, rig.token, clip.name, QueryMode::raw, 1.0, true);
    if (const auto* error = std::get_if<protocol::Error>(&answer.body)) {
      if (error->code == ErrorCode::unauthorized && !context.options().token)
        throw CaseSkipped("the server wants a token for RIG_PLAYBACK (pass --token)");
      if (error->code == ErrorCode::rig_unavailable)
        throw CaseSkipped("the rig refuses selections now (" + error->text +
                          "): it must not be playing");
      require_error(answer, answer.request_id, ErrorCode::invalid_argument,
                    code_of(MessageType::rig_playback), "RIG_PLAYBACK.clip",
                    what +
                        ": a listed clip is either played or refused as one the rig's "
                        "channels cannot be mapped onto (SPEC 5.23)");
      continue;
    }
    require_selected(answer, state, what);
    rig.playable.push_back(clip);
  }
  if (rig.playable.empty()) throw CaseSkipped("the rig can play none of the listed clips");
  rig.state = *state;
  return rig;
}

void restore(RigSession& rig) {
  if (!rig.original) return;
  const Selection& s = *rig.original;
  std::optional<protocol::RigState> state = rig.state;
  require_selected(select(rig.connection, rig.token, s.clip, s.mode, s.speed, s.loop), state,
                   "restoring the selection STATS reported, " +
                       describe_choice(s.clip, s.mode, s.speed, s.loop));
}

void rig_playback_case(Context& context) {
  RigSession rig = open_rig_session(context);
  std::optional<protocol::RigState> state = rig.state;
  for (const protocol::ClipInfo& clip : rig.playable) {
    for (const auto& [mode, speed, loop] :
         {std::tuple{QueryMode::fit, 0.5, false}, std::tuple{QueryMode::raw, 2.0, true}}) {
      require_selected(select(rig.connection, rig.token, clip.name, mode, speed, loop), state,
                       describe_choice(clip.name, mode, speed, loop));
    }
    // The travelling loop needs a clip with one; otherwise unsupported (SPEC 5.23).
    const std::string what = describe_choice(clip.name, QueryMode::loop, 1.0, true);
    const protocol::Message answer =
        select(rig.connection, rig.token, clip.name, QueryMode::loop, 1.0, true);
    if (clip.loop.has_loop)
      require_selected(answer, state, what + " (CLIPS says it has a loop)");
    else
      require_error(answer, answer.request_id, ErrorCode::unsupported,
                    code_of(MessageType::rig_playback), "RIG_PLAYBACK.mode",
                    what + " on a clip without a loop (SPEC 5.23)");
  }
  require_alive(rig.connection, "RIG_PLAYBACK selections");
  restore(rig);
}

// Sends a hand-made RIG_PLAYBACK and expects ERROR `code` naming `field`; the session goes on.
void expect_playback_refusal(Connection& connection, const std::vector<std::byte>& payload,
                             ErrorCode code, std::string_view field, const std::string& what) {
  const std::uint32_t id = connection.next_id();
  connection.send_bytes(raw_frame(code_of(MessageType::rig_playback), 0, id, payload));
  require_error(connection.reply_to(id, what), id, code, code_of(MessageType::rig_playback), field,
                what);
  require_alive(connection, what);
}

void rig_playback_fields_case(Context& context) {
  RigSession rig = open_rig_session(context);
  const std::string& clip = rig.playable.front().name;
  const std::string& token = rig.token;
  const auto raw = static_cast<std::uint8_t>(QueryMode::raw);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Connection& connection = rig.connection;

  // Well-formed but unusable: the server's own checks (SPEC 5.23, 6).
  expect_playback_refusal(connection,
                          playback_payload(token, context.missing_clip_name(), raw, 1.0, 1),
                          ErrorCode::unknown_clip, "RIG_PLAYBACK.clip",
                          "RIG_PLAYBACK of a clip the server does not list (SPEC 5.23)");
  expect_playback_refusal(connection, playback_payload(token, clip, raw, kAbsurdSpeed, 1),
                          ErrorCode::invalid_argument, "RIG_PLAYBACK.speed",
                          "RIG_PLAYBACK speed 1e9, above any server's limit (SPEC 5.23)");
  if (context.options().token)
    expect_playback_refusal(connection, playback_payload(token + "-wrong", clip, raw, 1.0, 1),
                            ErrorCode::unauthorized, "RIG_PLAYBACK.token",
                            "RIG_PLAYBACK with a wrong token (SPEC 5.23)");

  // Payload validation (SPEC 3; vectors rig_playback_*): malformed_payload naming the field.
  struct Bad {
    const char* what;
    const char* field;
    std::vector<std::byte> payload;
  };
  std::vector<Bad> bad{
      {"an empty clip name", "RIG_PLAYBACK.clip", playback_payload(token, "", raw, 1.0, 1)},
      {"mode 3", "RIG_PLAYBACK.mode", playback_payload(token, clip, 3, 1.0, 1)},
      {"mode 255", "RIG_PLAYBACK.mode", playback_payload(token, clip, 255, 1.0, 1)},
      {"speed 0", "RIG_PLAYBACK.speed", playback_payload(token, clip, raw, 0.0, 1)},
      {"speed -1", "RIG_PLAYBACK.speed", playback_payload(token, clip, raw, -1.0, 1)},
      {"speed NaN", "RIG_PLAYBACK.speed", playback_payload(token, clip, raw, nan, 1)},
      {"speed +inf", "RIG_PLAYBACK.speed", playback_payload(token, clip, raw, inf, 1)},
      {"loop byte 2", "RIG_PLAYBACK.loop", playback_payload(token, clip, raw, 1.0, 2)},
  };
  auto trailing = playback_payload(token, clip, raw, 1.0, 1);
  trailing.push_back(std::byte{0});
  bad.push_back({"a trailing byte", "RIG_PLAYBACK", std::move(trailing)});
  auto truncated = playback_payload(token, clip, raw, 1.0, 1);
  truncated.resize(truncated.size() - 3);
  bad.push_back({"the speed cut short", "RIG_PLAYBACK.speed", std::move(truncated)});
  for (const Bad& b : bad)
    expect_playback_refusal(connection, b.payload, ErrorCode::malformed_payload, b.field,
                            std::string("RIG_PLAYBACK with ") + b.what + " (SPEC 3)");

  // None of the refusals changed the rig state.
  std::optional<protocol::RigState> state = rig.state;
  require_selected(select(connection, token, clip, QueryMode::raw, 1.0, true), state,
                   "after the refusals, " + describe_choice(clip, QueryMode::raw, 1.0, true));
  restore(rig);
}

// The RIG_STATUS state after `command` on `connection` (CaseSkipped when the server will not
// let this client move the rig now: no token, or the rig cannot be armed).
protocol::RigState rig_control(Connection& connection, const Context& context,
                               protocol::RigCommand command, const std::string& what) {
  const std::uint32_t id = connection.send(protocol::RigControl{token_of(context), command, 0.0});
  const protocol::Message answer = connection.reply_to(id, what);
  if (const auto* error = std::get_if<protocol::Error>(&answer.body)) {
    if (error->code == ErrorCode::unauthorized && !context.options().token)
      throw CaseSkipped("the server wants a token for RIG_CONTROL (pass --token)");
    if (error->code == ErrorCode::rig_unavailable)
      throw CaseSkipped(what + " refused now (" + error->text + ")");
  }
  const auto& status = require_body<protocol::RigStatus>(
      answer, what + " must be answered with RIG_STATUS (SPEC 5.21)");
  require(status.command == command, what + ": RIG_STATUS.command is " +
                                         std::string(protocol::rig_command_name(status.command)) +
                                         " (SPEC 5.22)");
  return status.state;
}

// SPEC 5.21, the client deadman: the rig must not go on `running` once the session whose arm
// or start was accepted last has ended.
void rig_deadman_case(Context& context) {
  require_capability(context, "rig-control");
  if (!context.options().allow_motion)
    throw CaseSkipped("arms and plays the rig: pass --allow-motion where the rig may move");
  Connection watcher = context.session();
  {
    Connection controller = context.session();
    rig_control(controller, context, protocol::RigCommand::arm, "RIG_CONTROL arm");
    const protocol::RigState playing =
        rig_control(controller, context, protocol::RigCommand::start, "RIG_CONTROL start");
    require(playing == protocol::RigState::running,
            "RIG_CONTROL start on an armed rig: state " +
                std::string(protocol::rig_state_name(playing)) + ", expected running (SPEC 5.21)");
  }  // the controlling session ends: its connection closes
  // `seek` is answered in any state with the state, and changes nothing but the clip time.
  const auto deadline = std::chrono::steady_clock::now() + context.options().timeout;
  protocol::RigState state = protocol::RigState::running;
  while (state == protocol::RigState::running && std::chrono::steady_clock::now() < deadline) {
    state = rig_control(watcher, context, protocol::RigCommand::seek, "RIG_CONTROL seek 0");
    if (state == protocol::RigState::running)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Put the rig back at rest before judging.
  rig_control(watcher, context, protocol::RigCommand::disarm, "RIG_CONTROL disarm");
  require(state != protocol::RigState::running,
          "the rig was still running " + std::to_string(context.options().timeout.count()) +
              " ms after the session that armed and started it closed its connection (SPEC "
              "5.21: the client deadman stops or holds it)");
}

}  // namespace

std::vector<Case> rig_cases() {
  return {
      {"rig_playback",
       "RIG_PLAYBACK of each playable clip and mode: RIG_STATUS select, state unchanged; loop "
       "on a clip without one: unsupported (capability rig-playback)",
       rig_playback_case},
      {"rig_playback_fields",
       "RIG_PLAYBACK unknown clip, absurd speed, wrong token, bad mode/speed/loop bytes: the "
       "SPEC's error code naming the field (capability rig-playback)",
       rig_playback_fields_case},
      {"rig_deadman",
       "arm and start from one session, close it: another session sees the rig leave running "
       "(SPEC 5.21 client deadman; capability rig-control, needs --allow-motion)",
       rig_deadman_case},
  };
}

}  // namespace mocap::conformance
