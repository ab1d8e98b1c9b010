// Roles (SPEC 1.2): every request from a session of each role is served, or refused ERROR
// `unauthorized` naming the role it needs, exactly as SPEC's role table says; RIG_CONTROL
// `estop` is served to everyone.
//
// A session's role is the server's business (its client certificate's, else the anonymous
// role) and WELCOME does not announce it, so the suite is told: --session-role, which defaults
// to `observer` once a --role-token is given (mocapd's anonymous_role "auto" with credentials,
// docs/server.md "Roles"). Only RELOAD, RIG_CONTROL and RIG_PLAYBACK carry a token, so the
// --role-token cases check those with the higher of the session's and the token's role, and the
// other requests with the session's.
//
// Served requests really happen: RELOAD reloads the server's clips, and with a rig (capability
// rig-control) the rig role's arm, start, seek, stop and disarm move it and every role's estop
// latches its e-stop, so with a rig the cases run only with --allow-motion.

#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;
using protocol::RigCommand;

// SPEC 1.2's roles, each allowing everything the one before it does.
enum class Role { none, observer, operator_, rig };

constexpr std::string_view role_name(Role role) {
  switch (role) {
    case Role::none:
      return "none";
    case Role::observer:
      return "observer";
    case Role::operator_:
      return "operator";
    case Role::rig:
      return "rig";
  }
  return "?";
}

Role role_named(const std::string& name) {
  for (Role role : {Role::none, Role::observer, Role::operator_, Role::rig})
    if (role_name(role) == name) return role;
  // main.cpp checks the names; a name that gets here is a suite bug.
  throw CaseFailure("unknown role '" + name + "'");
}

// One row of the matrix: what is sent, the role SPEC's table says it needs, the capability
// without which the server need not serve it at all, and whether it carries a token.
struct RoleRequest {
  std::string what;
  Role needed;
  std::string capability;  // empty: always offered
  bool carries_token;
};

const std::vector<RoleRequest>& role_table() {
  static const std::vector<RoleRequest> table{
      {"LIST_CLIPS", Role::observer, "", false},
      {"GET_SKELETON", Role::observer, "", false},
      {"QUERY", Role::observer, "query", false},
      {"SUBSCRIBE", Role::observer, "subscribe", false},
      {"UNSUBSCRIBE", Role::observer, "subscribe", false},
      {"TIME", Role::observer, "time", false},
      {"STATS", Role::observer, "stats", false},
      {"RELOAD", Role::operator_, "reload", true},
      {"RIG_PLAYBACK", Role::rig, "rig-playback", true},
      {"RIG_CONTROL arm", Role::rig, "rig-control", true},
      {"RIG_CONTROL start", Role::rig, "rig-control", true},
      {"RIG_CONTROL seek", Role::rig, "rig-control", true},
      {"RIG_CONTROL stop", Role::rig, "rig-control", true},
      {"RIG_CONTROL disarm", Role::rig, "rig-control", true},
      {"RIG_CONTROL estop", Role::none, "rig-control", true},
  };
  return table;
}

// The request of a row, on `clip`, with `token` in its token field.
protocol::Body request_of(const RoleRequest& row, const std::string& clip, const std::string& token,
                          std::uint32_t subscription) {
  const auto rig_control = [&](RigCommand command, double seek_time) -> protocol::Body {
    return protocol::RigControl{token, command, seek_time};
  };
  if (row.what == "LIST_CLIPS") return protocol::ListClips{};
  if (row.what == "GET_SKELETON") return protocol::GetSkeleton{clip};
  if (row.what == "QUERY") {
    protocol::Query query;
    query.clip = clip;
    query.mode = protocol::QueryMode::raw;
    query.kind = protocol::PoseKind::world_tips;
    query.times = {0.0};
    return query;
  }
  if (row.what == "SUBSCRIBE") {
    protocol::Subscribe subscribe;
    subscribe.clip = clip;
    subscribe.mode = protocol::QueryMode::raw;
    subscribe.kind = protocol::PoseKind::world_tips;
    subscribe.repeat = true;  // runs until UNSUBSCRIBE
    subscribe.rate_hz = 10.0;
    return subscribe;
  }
  if (row.what == "UNSUBSCRIBE") return protocol::Unsubscribe{subscription};
  if (row.what == "TIME") return protocol::TimeRequest{12345};
  if (row.what == "STATS") return protocol::StatsRequest{};
  if (row.what == "RELOAD") return protocol::Reload{token};
  if (row.what == "RIG_PLAYBACK") {
    protocol::RigPlayback playback;
    playback.token = token;
    playback.clip = clip;
    return playback;
  }
  if (row.what == "RIG_CONTROL arm") return rig_control(RigCommand::arm, 0.0);
  if (row.what == "RIG_CONTROL start") return rig_control(RigCommand::start, 0.0);
  if (row.what == "RIG_CONTROL seek") return rig_control(RigCommand::seek, 0.0);
  if (row.what == "RIG_CONTROL stop") return rig_control(RigCommand::stop, 0.0);
  if (row.what == "RIG_CONTROL disarm") return rig_control(RigCommand::disarm, 0.0);
  return rig_control(RigCommand::estop, 0.0);
}

// The session's role: --session-role, else observer when role tokens were given.
std::optional<Role> session_role(const Context& context) {
  const Options& options = context.options();
  if (options.session_role) return role_named(*options.session_role);
  if (!options.role_tokens.empty()) return Role::observer;
  return std::nullopt;
}

// Sends every row from one session of role `session`, the token-carrying ones with `token`
// (which grants `token_role`), and requires each answer to be what the table says.
void check_role_matrix(Context& context, Role session, const std::string& token, Role token_role) {
  if (context.has_capability("rig-control") && !context.options().allow_motion)
    throw CaseSkipped(
        "the server has a rig: the role matrix arms, starts and e-stops it (for a role that may), "
        "so it runs only with --allow-motion");
  // A session below observer may not list the clips; its requests naming one are refused for
  // the role before the name is looked at, except RIG_PLAYBACK with a rig token, which may
  // then be refused for the name (unknown_clip: past the role check, so served).
  const std::string clip =
      session >= Role::observer ? context.any_clip().name : "clip-unlisted-for-this-role";
  Connection connection = context.session();
  const std::string who =
      "a session of role " + std::string(role_name(session)) +
      (token.empty() ? std::string(" without a token")
                     : " with the token of role " + std::string(role_name(token_role)));
  std::uint32_t subscription = 1;  // replaced by the SUBSCRIBE's when it is served
  for (const RoleRequest& row : role_table()) {
    // Every answer comes on the same session: a refusal must not end it (48 is "continue").
    if (!row.capability.empty() && !context.has_capability(row.capability)) continue;
    const Role held = row.carries_token ? std::max(session, token_role) : session;
    const std::string what = row.what + " from " + who + " (SPEC 1.2: needs role " +
                             std::string(role_name(row.needed)) + ")";
    const protocol::Body body = request_of(row, clip, row.carries_token ? token : "", subscription);
    const MessageType type = protocol::message_type(body);
    const std::uint32_t id = connection.send(body);
    const protocol::Message reply = connection.reply_to(id, what);
    const auto* error = std::get_if<protocol::Error>(&reply.body);
    if (held < row.needed) {
      require_error(reply, id, ErrorCode::unauthorized, code_of(type), role_name(row.needed),
                    what + " must be refused unauthorized naming the role it needs");
      continue;
    }
    require(error == nullptr || error->code != ErrorCode::unauthorized,
            what + " must be served: " + describe(reply));
    // The observer requests cannot fail here; RELOAD and the rig may refuse for their own
    // reasons (nothing to reload from, the rig's state), never for the role.
    if (row.needed == Role::observer)
      require(error == nullptr, what + " must be answered in full: " + describe(reply));
    if (const auto* subscribed = std::get_if<protocol::Subscribed>(&reply.body))
      subscription = subscribed->subscription_id;
  }
}

void session_role_case(Context& context) {
  const std::optional<Role> session = session_role(context);
  if (!session)
    throw CaseSkipped(
        "the server's role for this session is not announced (SPEC 1.2): give --session-role "
        "or --role-token");
  check_role_matrix(context, *session, "", Role::none);
}

void token_role_case(Context& context, Role role) {
  const std::string name(role_name(role));
  const auto token = context.options().role_tokens.find(name);
  if (token == context.options().role_tokens.end())
    throw CaseSkipped("no --role-token " + name + "=TOKEN given");
  check_role_matrix(context, *session_role(context), token->second, role);
}

}  // namespace

std::vector<Case> role_cases() {
  std::vector<Case> cases{
      {"roles_session",
       "every request without a token: served or unauthorized as SPEC 1.2's table says for "
       "the session's role (--session-role)",
       session_role_case},
  };
  for (Role role : {Role::observer, Role::operator_, Role::rig}) {
    const std::string name(role_name(role));
    cases.push_back({"roles_token_" + name,
                     "every request, RELOAD / RIG_* with the " + name +
                         " token: served or unauthorized as SPEC 1.2 says (--role-token " + name +
                         "=T)",
                     [role](Context& context) { token_role_case(context, role); }});
  }
  return cases;
}

}  // namespace mocap::conformance
