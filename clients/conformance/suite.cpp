#include "suite.hpp"

#include <algorithm>
#include <sstream>

namespace mocap::conformance {

Connection Context::connect(int receive_buffer) const {
  return Connection(options_.endpoint, options_.timeout, receive_buffer, options_.tls);
}

Connection Context::session() const {
  Connection connection = connect();
  connection.handshake();
  return connection;
}

const protocol::Welcome& Context::welcome() {
  std::scoped_lock lock(mutex_);
  if (!welcome_) welcome_ = connect().handshake();
  return *welcome_;
}

bool Context::has_capability(std::string_view name) {
  const auto& capabilities = welcome().capabilities;
  return std::find(capabilities.begin(), capabilities.end(), name) != capabilities.end();
}

const std::vector<protocol::ClipInfo>& Context::clips() {
  std::scoped_lock lock(mutex_);
  if (!clips_) {
    Connection connection = session();
    const std::uint32_t id = connection.send(protocol::ListClips{});
    clips_ = require_body<protocol::Clips>(connection.reply_to(id, "LIST_CLIPS"),
                                           "LIST_CLIPS must be answered with CLIPS (SPEC 5.4)")
                 .clips;
  }
  return *clips_;
}

const protocol::ClipInfo& Context::any_clip() {
  const auto& list = clips();
  if (list.empty()) throw CaseSkipped("the server lists no clips");
  return list.front();
}

std::optional<protocol::ClipInfo> Context::loop_clip() {
  for (const auto& clip : clips())
    if (clip.loop.has_loop) return clip;
  return std::nullopt;
}

const protocol::Skeleton& Context::skeleton(const std::string& clip) {
  std::scoped_lock lock(mutex_);
  auto it = skeletons_.find(clip);
  if (it == skeletons_.end()) {
    Connection connection = session();
    const std::uint32_t id = connection.send(protocol::GetSkeleton{clip});
    auto skeleton =
        require_body<protocol::Skeleton>(connection.reply_to(id, "GET_SKELETON " + clip),
                                         "GET_SKELETON must be answered with SKELETON (SPEC 5.6)");
    require(skeleton.clip == clip,
            "SKELETON.clip is \"" + skeleton.clip + "\", asked for \"" + clip + "\" (SPEC 5.7)");
    it = skeletons_.emplace(clip, std::move(skeleton)).first;
  }
  return it->second;
}

std::string Context::missing_clip_name() {
  std::string name = "no-such-clip";
  const auto& list = clips();
  while (std::any_of(list.begin(), list.end(),
                     [&](const protocol::ClipInfo& clip) { return clip.name == name; }))
    name += "-x";
  return name;
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (auto group : {framing_cases, request_error_cases, query_cases, stream_cases, rig_cases,
                     loop_time_cases, hardening_cases, pose_consistency_cases, role_cases}) {
    auto part = group();
    cases.insert(cases.end(), std::make_move_iterator(part.begin()),
                 std::make_move_iterator(part.end()));
  }
  return cases;
}

void require_capability(Context& context, std::string_view name) {
  if (!context.has_capability(name))
    throw CaseSkipped("the server does not offer capability " + std::string(name));
}

std::uint16_t code_of(protocol::MessageType type) { return static_cast<std::uint16_t>(type); }

std::string describe(const protocol::Message& message) {
  std::ostringstream text;
  text << protocol::message_type_name(protocol::message_type(message.body)) << " (request id "
       << message.request_id << ")";
  if (const auto* error = std::get_if<protocol::Error>(&message.body))
    text << " code " << static_cast<int>(error->code) << " "
         << protocol::error_code_name(error->code) << " \"" << error->text << "\"";
  return text.str();
}

protocol::Error require_error(const protocol::Message& message, std::uint32_t request_id,
                              protocol::ErrorCode code, std::optional<std::uint16_t> failed_type,
                              std::string_view text_contains, const std::string& what) {
  const auto want = std::string(protocol::error_code_name(code)) + " (" +
                    std::to_string(static_cast<int>(code)) + ")";
  const auto* error = std::get_if<protocol::Error>(&message.body);
  require(error != nullptr, what + ": expected ERROR " + want + ", got " + describe(message));
  require(error->code == code, what + ": expected ERROR " + want + ", got " + describe(message));
  require(message.request_id == request_id, what + ": ERROR carries request id " +
                                                std::to_string(message.request_id) + ", expected " +
                                                std::to_string(request_id) + " (SPEC 5.3)");
  if (failed_type)
    require(error->failed_type == *failed_type,
            what + ": ERROR.failed_type is " + std::to_string(error->failed_type) + ", expected " +
                std::to_string(*failed_type) + " (SPEC 5.3)");
  require(!error->text.empty(), what + ": ERROR.text is empty (SPEC 5.3: it names what and where)");
  if (!text_contains.empty())
    require(error->text.find(text_contains) != std::string::npos,
            what + ": ERROR.text \"" + error->text + "\" does not name \"" +
                std::string(text_contains) + "\"");
  return *error;
}

std::vector<protocol::Body> requests_naming(Context& context, const std::string& clip) {
  using protocol::PoseKind;
  using protocol::QueryMode;
  std::vector<protocol::Body> requests{protocol::GetSkeleton{clip}};
  if (context.has_capability("query"))
    requests.push_back(
        protocol::Query{clip, QueryMode::raw, PoseKind::world_tips, false, {}, {0.0}});
  if (context.has_capability("subscribe"))
    requests.push_back(protocol::Subscribe{
        clip, QueryMode::raw, PoseKind::world_tips, false, false, 10.0, 0.0, 1.0, {}});
  return requests;
}

void require_alive(Connection& connection, const std::string& after) {
  const std::uint32_t id = connection.send(protocol::TimeRequest{42});
  const protocol::Message reply = connection.reply_to(id, "TIME after " + after);
  require_body<protocol::TimeReply>(
      reply, "the session must go on after " + after + " (SPEC 2.2): TIME answered with");
}

}  // namespace mocap::conformance
