// mocap-conformance's role cases (roles_session, roles_token_*) against a scripted server of
// SPEC 1.2's roles and 5.21's rig: they pass when it keeps the rules, and fail when a request the
// role may send is refused for another reason or never really served.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "mocap/protocol/messages.hpp"
#include "roles.hpp"
#include "scripted_server.hpp"

namespace {

using namespace mocap;
using conformance::Role;
using protocol::ErrorCode;
using protocol::Message;
using protocol::MessageType;
using protocol::RigCommand;
using protocol::RigState;
using test::ScriptedServer;

const std::map<std::string, Role> kTokens{{"observer-token", Role::observer},
                                          {"operator-token", Role::operator_},
                                          {"rig-token", Role::rig}};
const std::vector<std::string> kTokenArguments{"--role-token", "observer=observer-token",
                                               "--role-token", "operator=operator-token",
                                               "--role-token", "rig=rig-token"};
constexpr const char* kRoleCases =
    "roles_session,roles_token_observer,roles_token_operator,roles_token_rig";

// Which rule the server breaks.
enum class Flaw {
  none,
  malformed_reload,  // RELOAD from a role that may send it: malformed_payload
  rig_never_arms,    // arm is always refused rig_unavailable
};

// Every session has the server's anonymous role; a token raises it for its request (SPEC 1.2).
// The rig keeps its state across sessions, as a real one does: an e-stop stays latched until a
// disarm (SPEC 5.21).
struct RoleServer {
  Flaw flaw = Flaw::none;
  Role anonymous = Role::observer;
  RigState rig = RigState::disarmed;
  std::uint32_t next_subscription = 1;

  static Role needed(const protocol::Body& body) {
    if (const auto* control = std::get_if<protocol::RigControl>(&body))
      return control->command == RigCommand::estop ? Role::none : Role::rig;
    switch (protocol::message_type(body)) {
      case MessageType::hello:
        return Role::none;
      case MessageType::reload:
        return Role::operator_;
      case MessageType::rig_playback:
        return Role::rig;
      default:
        return Role::observer;
    }
  }

  static std::string token_of(const protocol::Body& body) {
    if (const auto* reload = std::get_if<protocol::Reload>(&body)) return reload->token;
    if (const auto* control = std::get_if<protocol::RigControl>(&body)) return control->token;
    if (const auto* playback = std::get_if<protocol::RigPlayback>(&body)) return playback->token;
    return "";
  }

  std::vector<Message> answer(const Message& m) {
    const auto type_code = static_cast<std::uint16_t>(protocol::message_type(m.body));
    const std::string name(protocol::message_type_name(protocol::message_type(m.body)));
    const auto refuse = [&](ErrorCode code, const std::string& text) -> std::vector<Message> {
      return {{m.request_id, protocol::Error{code, type_code, text}}};
    };
    const auto reply = [&](protocol::Body body) -> std::vector<Message> {
      return {{m.request_id, std::move(body)}};
    };
    Role held = anonymous;
    const std::string token = token_of(m.body);
    if (!token.empty()) {
      const auto found = kTokens.find(token);
      if (found == kTokens.end())
        return refuse(ErrorCode::unauthorized, name + ".token: missing or wrong auth token");
      held = std::max(held, found->second);
    }
    const Role role = needed(m.body);
    if (held < role)
      return refuse(ErrorCode::unauthorized,
                    name + ": needs role " + std::string(conformance::role_name(role)) +
                        "; this session is " + std::string(conformance::role_name(held)));
    const auto known_clip = [](const std::string& clip) { return clip == "walk"; };

    if (std::holds_alternative<protocol::Hello>(m.body))
      return reply(protocol::Welcome{
          protocol::kProtocolVersion,
          protocol::kMaxPayloadSize,
          "scripted roles",
          {"query", "subscribe", "time", "stats", "reload", "rig-control", "rig-playback"}});
    if (std::holds_alternative<protocol::ListClips>(m.body)) {
      protocol::ClipInfo clip;
      clip.name = "walk";
      clip.duration_s = 1.0;
      clip.fps = 120.0;
      clip.frame_count = 121;
      return reply(protocol::Clips{{clip}});
    }
    if (const auto* get = std::get_if<protocol::GetSkeleton>(&m.body)) {
      if (!known_clip(get->clip)) return refuse(ErrorCode::unknown_clip, "GET_SKELETON.clip");
      protocol::Skeleton skeleton;
      skeleton.clip = "walk";
      skeleton.name = "one";
      protocol::Bone root;
      root.name = "root";
      root.dofs = {protocol::Dof::tx, protocol::Dof::ty, protocol::Dof::tz};
      skeleton.bones = {root};
      return reply(skeleton);
    }
    if (const auto* query = std::get_if<protocol::Query>(&m.body)) {
      if (!known_clip(query->clip)) return refuse(ErrorCode::unknown_clip, "QUERY.clip");
      protocol::Poses poses;
      poses.layout = protocol::PoseLayout{query->kind, false, {0}, {3}};
      poses.clip_times = query->times;
      poses.values.assign(3 * query->times.size(), 0.0);
      return reply(poses);
    }
    if (const auto* subscribe = std::get_if<protocol::Subscribe>(&m.body)) {
      if (!known_clip(subscribe->clip)) return refuse(ErrorCode::unknown_clip, "SUBSCRIBE.clip");
      return reply(protocol::Subscribed{next_subscription++, subscribe->rate_hz});
    }
    if (const auto* unsubscribe = std::get_if<protocol::Unsubscribe>(&m.body))
      return reply(protocol::Unsubscribed{unsubscribe->subscription_id, 0, 0});
    if (const auto* time = std::get_if<protocol::TimeRequest>(&m.body))
      return reply(protocol::TimeReply{time->client_send_ns, 1000, 2000});
    if (std::holds_alternative<protocol::StatsRequest>(m.body))
      return reply(protocol::StatsReply{});
    if (std::holds_alternative<protocol::Reload>(m.body)) {
      if (flaw == Flaw::malformed_reload)
        return refuse(ErrorCode::malformed_payload, "RELOAD.token: not valid UTF-8");
      return reply(protocol::Reloaded{1});
    }
    if (const auto* playback = std::get_if<protocol::RigPlayback>(&m.body)) {
      if (!known_clip(playback->clip))
        return refuse(ErrorCode::unknown_clip,
                      "RIG_PLAYBACK.clip: no clip named " + playback->clip);
      if (rig == RigState::running)
        return refuse(ErrorCode::rig_unavailable, "RIG_PLAYBACK: the rig is playing");
      return reply(protocol::RigStatus{RigCommand::select, rig});
    }
    if (const auto* control = std::get_if<protocol::RigControl>(&m.body)) {
      const auto unavailable = [&](const std::string& why) {
        return refuse(ErrorCode::rig_unavailable, "RIG_CONTROL: " + why);
      };
      switch (control->command) {
        case RigCommand::arm:
          if (rig == RigState::estopped) return unavailable("the rig is e-stopped");
          if (flaw == Flaw::rig_never_arms) return unavailable("a device is unplugged");
          if (rig != RigState::running) rig = RigState::armed;
          break;
        case RigCommand::start:
          if (rig != RigState::armed && rig != RigState::running)
            return unavailable("the rig is not armed");
          rig = RigState::running;
          break;
        case RigCommand::stop:
          if (rig == RigState::running) rig = RigState::armed;
          break;
        case RigCommand::seek:
          break;
        case RigCommand::estop:
          rig = RigState::estopped;
          break;
        case RigCommand::disarm:
          rig = RigState::disarmed;  // also acknowledges an e-stop
          break;
        case RigCommand::select:
          return refuse(ErrorCode::invalid_argument, "RIG_CONTROL.command: select");
      }
      return reply(protocol::RigStatus{control->command, rig});
    }
    return {};
  }
};

test::CommandResult run_role_cases(RoleServer& roles, const std::vector<std::string>& extra) {
  ScriptedServer server([&](const Message& m) { return roles.answer(m); });
  std::vector<std::string> command{MOCAP_CONFORMANCE_PATH, "--timeout", "2", "--allow-motion"};
  command.insert(command.end(), kTokenArguments.begin(), kTokenArguments.end());
  command.insert(command.end(), extra.begin(), extra.end());
  command.insert(command.end(), {"--case", kRoleCases, server.address()});
  return test::run_command(command);
}

TEST(ConformanceRoles, PassOnAServerThatKeepsTheRoles) {
  for (const Role anonymous : {Role::observer, Role::none}) {
    SCOPED_TRACE(std::string(conformance::role_name(anonymous)));
    RoleServer roles;
    roles.anonymous = anonymous;
    const auto result = run_role_cases(
        roles, anonymous == Role::none ? std::vector<std::string>{"--session-role", "none"}
                                       : std::vector<std::string>{});
    EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("4 passed, 0 failed"), std::string::npos) << result.out;
    // The rig role's matrix comes last and ends with estop, then disarm: the rig is left at rest.
    EXPECT_EQ(roles.rig, RigState::disarmed) << static_cast<int>(roles.rig);
  }
}

TEST(ConformanceRoles, FailWhenAServedRequestIsRefusedForAnotherReason) {
  RoleServer roles;
  roles.flaw = Flaw::malformed_reload;
  const auto result = run_role_cases(roles, {});
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL roles_token_operator: RELOAD from a session of role observer "
                            "with the token of role operator (SPEC 1.2: needs role operator) must "
                            "be served, answered RELOADED or ERROR invalid_argument: got ERROR"),
            std::string::npos)
      << result.out;
  // Refused for the role where SPEC says so, the RELOAD rows of the other cases still pass.
  EXPECT_NE(result.out.find("PASS roles_session"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("PASS roles_token_observer"), std::string::npos) << result.out;
}

TEST(ConformanceRoles, FailWhenTheRigIsNeverReallyDriven) {
  RoleServer roles;
  roles.flaw = Flaw::rig_never_arms;
  const auto result = run_role_cases(roles, {});
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL roles_token_rig: RIG_CONTROL arm from a session of role "
                            "observer with the token of role rig (SPEC 1.2: needs role rig) must "
                            "be served, answered RIG_STATUS: got ERROR"),
            std::string::npos)
      << result.out;
}

TEST(ConformanceRoles, RoleOptionsTakeTheNamesOfSpecRoles) {
  const auto exit_code = [](std::vector<std::string> options) {
    options.insert(options.begin(), MOCAP_CONFORMANCE_PATH);
    options.insert(options.end(), {"--list"});
    return test::run_command(options).exit_code;
  };
  EXPECT_EQ(exit_code({"--session-role", "none"}), 0);
  EXPECT_EQ(exit_code({"--session-role", "operator", "--role-token", "rig=t"}), 0);
  // A credential's role is never none; a name outside SPEC 1.2's table is a usage error.
  EXPECT_EQ(exit_code({"--role-token", "none=t"}), 2);
  EXPECT_EQ(exit_code({"--role-token", "admin=t"}), 2);
  EXPECT_EQ(exit_code({"--role-token", "rig=a", "--role-token", "rig=b"}), 2);
  EXPECT_EQ(exit_code({"--session-role", "operator_"}), 2);
}

}  // namespace
