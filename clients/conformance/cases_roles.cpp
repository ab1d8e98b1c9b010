// Roles (SPEC 1.2): every request from a session of each role is served, or refused ERROR
// `unauthorized` naming the role it needs, exactly as SPEC's role table says; RIG_CONTROL
// `estop` is served to everyone. A served request must get the answer SPEC gives it (its reply,
// or one of the few refusals its row lists that are no matter of the role), so one refused for
// anything else (`malformed_payload`, `rig_unavailable`, ...) fails the case.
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
// latches its e-stop, so with a rig the cases run only with --allow-motion. A matrix that may
// drive the rig first brings it to rest (disarm acknowledges an e-stop an earlier matrix
// latched, SPEC 5.21), so its arm and start are really served, and it ends with estop, then
// disarm, leaving the rig disarmed.

#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "roles.hpp"
#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;
using protocol::RigCommand;

// What a row's request is made of.
struct RequestInputs {
  const std::string& clip;
  const std::string& token;  // the row's token: empty for a row without one
  std::uint32_t subscription;
};

// One row of the matrix: what is sent, the role SPEC's table says it needs, the capability
// without which the server need not serve it at all, and how a served request is answered.
struct RoleRequest {
  std::string what;
  Role needed = Role::observer;
  std::string capability;  // empty: always offered
  bool carries_token = false;
  // Served on a clip this session cannot list (below observer), it is refused unknown_clip.
  bool names_clip = false;
  std::function<protocol::Body(const RequestInputs&)> request;
  MessageType reply = MessageType::error;   // when served (a RIG_STATUS echoes the command, 5.22)
  std::vector<ErrorCode> refusals_allowed;  // when served: no matter of the role
};

protocol::Body query_of(const RequestInputs& inputs) {
  protocol::Query query;
  query.clip = inputs.clip;
  query.mode = protocol::QueryMode::raw;
  query.kind = protocol::PoseKind::world_tips;
  query.times = {0.0};
  return query;
}

protocol::Body subscribe_of(const RequestInputs& inputs) {
  protocol::Subscribe subscribe;
  subscribe.clip = inputs.clip;
  subscribe.mode = protocol::QueryMode::raw;
  subscribe.kind = protocol::PoseKind::world_tips;
  subscribe.repeat = true;  // runs until UNSUBSCRIBE
  subscribe.rate_hz = 10.0;
  return subscribe;
}

protocol::Body playback_of(const RequestInputs& inputs) {
  protocol::RigPlayback playback;
  playback.token = inputs.token;
  playback.clip = inputs.clip;
  return playback;
}

RoleRequest rig_control_row(RigCommand command, Role needed) {
  return {.what = "RIG_CONTROL " + std::string(protocol::rig_command_name(command)),
          .needed = needed,
          .capability = "rig-control",
          .carries_token = true,
          .names_clip = false,
          .request = [command](const RequestInputs& inputs) -> protocol::Body {
            return protocol::RigControl{inputs.token, command, 0.0};
          },
          .reply = MessageType::rig_status,
          .refusals_allowed = {}};
}

// In the order sent, on one session.
const std::vector<RoleRequest>& role_table() {
  using In = const RequestInputs&;
  static const std::vector<RoleRequest> table{
      {.what = "LIST_CLIPS",
       .needed = Role::observer,
       .capability = "",
       .carries_token = false,
       .names_clip = false,
       .request = [](In) -> protocol::Body { return protocol::ListClips{}; },
       .reply = MessageType::clips,
       .refusals_allowed = {}},
      {.what = "GET_SKELETON",
       .needed = Role::observer,
       .capability = "",
       .carries_token = false,
       .names_clip = true,
       .request = [](In inputs) -> protocol::Body { return protocol::GetSkeleton{inputs.clip}; },
       .reply = MessageType::skeleton,
       .refusals_allowed = {}},
      {.what = "QUERY",
       .needed = Role::observer,
       .capability = "query",
       .carries_token = false,
       .names_clip = true,
       .request = query_of,
       .reply = MessageType::poses,
       .refusals_allowed = {}},
      {.what = "SUBSCRIBE",
       .needed = Role::observer,
       .capability = "subscribe",
       .carries_token = false,
       .names_clip = true,
       .request = subscribe_of,
       .reply = MessageType::subscribed,
       .refusals_allowed = {}},
      {.what = "UNSUBSCRIBE",
       .needed = Role::observer,
       .capability = "subscribe",
       .carries_token = false,
       .names_clip = false,
       .request = [](In inputs) -> protocol::Body {
         return protocol::Unsubscribe{inputs.subscription};
       },
       .reply = MessageType::unsubscribed,
       .refusals_allowed = {}},
      {.what = "TIME",
       .needed = Role::observer,
       .capability = "time",
       .carries_token = false,
       .names_clip = false,
       .request = [](In) -> protocol::Body { return protocol::TimeRequest{12345}; },
       .reply = MessageType::time_reply,
       .refusals_allowed = {}},
      {.what = "STATS",
       .needed = Role::observer,
       .capability = "stats",
       .carries_token = false,
       .names_clip = false,
       .request = [](In) -> protocol::Body { return protocol::StatsRequest{}; },
       .reply = MessageType::stats_reply,
       .refusals_allowed = {}},
      // A reload that fails on the server's own clip configuration keeps the served clips and
      // is refused invalid_argument (mocapd serving its demo clip has none to reload:
      // docs/server.md "No clips").
      {.what = "RELOAD",
       .needed = Role::operator_,
       .capability = "reload",
       .carries_token = true,
       .names_clip = false,
       .request = [](In inputs) -> protocol::Body { return protocol::Reload{inputs.token}; },
       .reply = MessageType::reloaded,
       .refusals_allowed = {ErrorCode::invalid_argument}},
      // The first listed clip may be one the rig's channels cannot be mapped onto (SPEC 5.23).
      {.what = "RIG_PLAYBACK",
       .needed = Role::rig,
       .capability = "rig-playback",
       .carries_token = true,
       .names_clip = true,
       .request = playback_of,
       .reply = MessageType::rig_status,
       .refusals_allowed = {ErrorCode::invalid_argument}},
      rig_control_row(RigCommand::arm, Role::rig),
      rig_control_row(RigCommand::start, Role::rig),
      rig_control_row(RigCommand::seek, Role::rig),
      rig_control_row(RigCommand::stop, Role::rig),
      // Before disarm, which acknowledges it (SPEC 5.21): the rig is left at rest, not e-stopped.
      rig_control_row(RigCommand::estop, Role::none),
      rig_control_row(RigCommand::disarm, Role::rig),
  };
  return table;
}

// "RIG_STATUS or ERROR invalid_argument"
std::string answers_text(const RoleRequest& row) {
  std::string text(protocol::message_type_name(row.reply));
  for (const ErrorCode code : row.refusals_allowed)
    text += " or ERROR " + std::string(protocol::error_code_name(code));
  return text;
}

// The command a RIG_STATUS answering `request` carries (SPEC 5.22, 5.23).
std::optional<RigCommand> echoed_command(const protocol::Body& request) {
  if (const auto* control = std::get_if<protocol::RigControl>(&request)) return control->command;
  if (std::holds_alternative<protocol::RigPlayback>(request)) return RigCommand::select;
  return std::nullopt;
}

// `reply` must be the answer SPEC gives the served request `body` of `row`.
void require_served(const RoleRequest& row, const protocol::Body& body, std::uint32_t id,
                    const protocol::Message& reply, bool clip_listed, const std::string& what) {
  const std::uint16_t type = code_of(protocol::message_type(body));
  if (row.names_clip && !clip_listed) {
    require_error(reply, id, ErrorCode::unknown_clip, type, "",
                  what +
                      " names a clip this session could not list: past the role check it "
                      "must be refused unknown_clip (SPEC 6)");
    return;
  }
  if (const auto* error = std::get_if<protocol::Error>(&reply.body)) {
    require(std::find(row.refusals_allowed.begin(), row.refusals_allowed.end(), error->code) !=
                row.refusals_allowed.end(),
            what + " must be served, answered " + answers_text(row) + ": got " + describe(reply));
    require_error(reply, id, error->code, type, "", what);
    return;
  }
  require(protocol::message_type(reply.body) == row.reply,
          what + " must be answered " + answers_text(row) + ": got " + describe(reply));
  if (const auto* status = std::get_if<protocol::RigStatus>(&reply.body)) {
    const RigCommand expected = *echoed_command(body);
    require(status->command == expected,
            what + ": RIG_STATUS.command is " +
                std::string(protocol::rig_command_name(status->command)) + ", expected " +
                std::string(protocol::rig_command_name(expected)) + " (SPEC 5.22)");
  }
}

// An earlier matrix's estop (served to every role) may have latched the rig's e-stop, which
// arm refuses: disarm acknowledges it and stops any playback (SPEC 5.21), so the rig rows that
// follow find the rig at rest.
void bring_rig_to_rest(Connection& connection, const std::string& token, const std::string& who) {
  const std::string what =
      "RIG_CONTROL disarm from " + who + ", bringing the rig to rest before the matrix (SPEC 5.21)";
  const std::uint32_t id = connection.send(protocol::RigControl{token, RigCommand::disarm, 0.0});
  const protocol::Message reply = connection.reply_to(id, what);
  const auto& status = require_body<protocol::RigStatus>(reply, what);
  require(status.command == RigCommand::disarm,
          what + ": RIG_STATUS.command is " +
              std::string(protocol::rig_command_name(status.command)) + " (SPEC 5.22)");
}

// The session's role: --session-role, else observer when role tokens were given.
std::optional<Role> session_role(const Context& context) {
  const Options& options = context.options();
  if (options.session_role) return options.session_role;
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
  // the role before the name is looked at, except RIG_PLAYBACK with a rig token, which is then
  // refused for the name (unknown_clip: past the role check, so served).
  const bool clip_listed = session >= Role::observer;
  const std::string clip = clip_listed ? context.any_clip().name : "clip-unlisted-for-this-role";
  Connection connection = context.session();
  const std::string who =
      "a session of role " + std::string(role_name(session)) +
      (token.empty() ? std::string(" without a token")
                     : " with the token of role " + std::string(role_name(token_role)));
  const Role token_rows_held = std::max(session, token_role);
  if (context.has_capability("rig-control") && token_rows_held >= Role::rig)
    bring_rig_to_rest(connection, token, who);
  std::uint32_t subscription = 1;  // replaced by the SUBSCRIBE's when it is served
  const std::string no_token;
  for (const RoleRequest& row : role_table()) {
    // Every answer comes on the same session: a refusal must not end it (48 is "continue").
    if (!row.capability.empty() && !context.has_capability(row.capability)) continue;
    const Role held = row.carries_token ? token_rows_held : session;
    const std::string what = row.what + " from " + who + " (SPEC 1.2: needs role " +
                             std::string(role_name(row.needed)) + ")";
    const protocol::Body body =
        row.request(RequestInputs{clip, row.carries_token ? token : no_token, subscription});
    const std::uint32_t id = connection.send(body);
    const protocol::Message reply = connection.reply_to(id, what);
    if (held < row.needed) {
      require_error(reply, id, ErrorCode::unauthorized, code_of(protocol::message_type(body)),
                    role_name(row.needed),
                    what + " must be refused unauthorized naming the role it needs");
      continue;
    }
    require_served(row, body, id, reply, clip_listed, what);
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
  const auto token = context.options().role_tokens.find(role);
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
