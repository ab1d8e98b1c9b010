#include "mocap/client/client.hpp"

#include <string>
#include <utility>

#include "frame_channel.hpp"
#include "socket.hpp"

namespace mocap::client {

namespace {

using protocol::Message;
using protocol::MessageType;

std::string type_name_of(const protocol::Body& body) {
  return std::string(protocol::message_type_name(protocol::message_type(body)));
}

}  // namespace

Client::Client(const Endpoint& endpoint, ClientOptions options)
    : endpoint_(endpoint), options_(std::move(options)) {
  channel_ = std::make_unique<detail::FrameChannel>(
      detail::Socket::connect(endpoint_, options_.timeout, options_.tls));
  handshake();
}

Client::~Client() = default;
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

void Client::handshake() {
  protocol::Hello hello{.versions = options_.versions, .client_name = options_.client_name};
  welcome_ = call<protocol::Welcome>(std::move(hello));
  bool offered = false;
  for (const std::uint16_t v : options_.versions) offered = offered || v == welcome_.version;
  if (!offered || !protocol::is_known_version(welcome_.version)) {
    channel_->close();
    throw ProtocolError("server picked protocol version " + std::to_string(welcome_.version) +
                        (offered ? ", which this client's codec does not speak"
                                 : ", which this client did not offer"));
  }
  channel_->set_version(welcome_.version);
}

bool Client::has_capability(std::string_view name) const {
  for (const std::string& capability : welcome_.capabilities)
    if (capability == name) return true;
  return false;
}

void Client::require_capability(std::string_view name) const {
  if (!has_capability(name))
    throw CapabilityError("server " + endpoint_.to_string() + " ('" + welcome_.server_name +
                          "') does not offer the '" + std::string(name) + "' capability");
}

std::uint32_t Client::next_request_id() noexcept {
  if (++last_request_id_ == 0) ++last_request_id_;  // 0 reads as "no request" in ERROR
  return last_request_id_;
}

std::int64_t Client::local_now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::uint32_t Client::send(protocol::Body request) {
  if (!channel_ || !channel_->is_open())
    throw ConnectionError("not connected to " + endpoint_.to_string());
  const std::uint32_t id = next_request_id();
  if (auto* time = std::get_if<protocol::TimeRequest>(&request))
    time->client_send_ns = static_cast<std::uint64_t>(local_now_ns());
  channel_->send(Message{.request_id = id, .body = std::move(request)},
                 detail::Clock::now() + options_.timeout);
  pending_.insert(id);
  return id;
}

std::vector<std::uint32_t> Client::send_batch(std::vector<protocol::Body> requests) {
  if (!channel_ || !channel_->is_open())
    throw ConnectionError("not connected to " + endpoint_.to_string());
  std::vector<Message> messages;
  std::vector<std::uint32_t> ids;
  for (protocol::Body& body : requests) {
    const std::uint32_t id = next_request_id();
    if (auto* time = std::get_if<protocol::TimeRequest>(&body))
      time->client_send_ns = static_cast<std::uint64_t>(local_now_ns());
    messages.push_back(Message{.request_id = id, .body = std::move(body)});
    ids.push_back(id);
  }
  channel_->send_batch(messages, detail::Clock::now() + options_.timeout);
  pending_.insert(ids.begin(), ids.end());
  return ids;
}

Message Client::wait(std::uint32_t request_id) {
  if (!pending_.contains(request_id) && !replies_.contains(request_id))
    throw std::invalid_argument("wait: request " + std::to_string(request_id) +
                                " was not sent or was already collected");
  const auto deadline = detail::Clock::now() + options_.timeout;
  while (true) {
    if (auto found = replies_.find(request_id); found != replies_.end()) {
      Message reply = std::move(found->second);
      replies_.erase(found);
      if (const auto* error = std::get_if<protocol::Error>(&reply.body))
        throw ServerError(error->code, reply.request_id, error->failed_type, error->text);
      return reply;
    }
    if (!read_one(deadline))
      throw ConnectionError("no reply from " + endpoint_.to_string() + " to request " +
                            std::to_string(request_id) + " within " +
                            std::to_string(options_.timeout.count()) + " ms");
  }
}

template <typename Reply>
Reply Client::call(protocol::Body request) {
  const std::string request_name = type_name_of(request);
  Message reply = wait(send(std::move(request)));
  if (auto* body = std::get_if<Reply>(&reply.body)) return std::move(*body);
  throw ProtocolError("server answered " + request_name + " request " +
                      std::to_string(reply.request_id) + " with " + type_name_of(reply.body));
}

bool Client::read_one(detail::Clock::time_point deadline) {
  std::optional<Message> message = channel_->receive(deadline);
  if (!message) return false;
  file_message(std::move(*message));
  return true;
}

void Client::queue_event(Event&& event) {
  if (events_.size() >= options_.max_queued_poses) {
    // Keep the newest poses, as the server does for slow consumers; never drop an end marker.
    for (auto it = events_.begin(); it != events_.end(); ++it) {
      if (std::holds_alternative<protocol::Pose>(*it)) {
        events_.erase(it);
        ++client_dropped_;
        break;
      }
    }
  }
  events_.push_back(std::move(event));
}

void Client::file_message(Message&& message) {
  if (auto* pose = std::get_if<protocol::Pose>(&message.body)) {
    if (subscriptions_.contains(pose->subscription_id)) queue_event(std::move(*pose));
    return;
  }
  if (auto* subscribed = std::get_if<protocol::Subscribed>(&message.body)) {
    // Register at once: POSE frames may follow before subscribe() collects this reply.
    subscriptions_.try_emplace(subscribed->subscription_id, std::make_shared<Subscription>());
  }
  if (std::holds_alternative<protocol::TimeReply>(message.body))
    time_receive_ns_[message.request_id] = static_cast<std::uint64_t>(local_now_ns());

  if (pending_.erase(message.request_id) > 0) {
    replies_.insert_or_assign(message.request_id, std::move(message));
    return;
  }
  // Not a reply to anything outstanding: a stream the server ended, or a session-level error.
  if (auto* ended = std::get_if<protocol::Unsubscribed>(&message.body)) {
    if (subscriptions_.contains(ended->subscription_id)) queue_event(std::move(*ended));
    return;
  }
  if (const auto* error = std::get_if<protocol::Error>(&message.body)) {
    channel_->close();
    throw ServerError(error->code, message.request_id, error->failed_type,
                      "unsolicited: " + error->text);
  }
  channel_->close();
  throw ProtocolError("unexpected " + type_name_of(message.body) + " from the server (request " +
                      std::to_string(message.request_id) + " is not outstanding)");
}

std::vector<protocol::ClipInfo> Client::list_clips() {
  return call<protocol::Clips>(protocol::ListClips{}).clips;
}

protocol::Skeleton Client::get_skeleton(const std::string& clip) {
  return call<protocol::Skeleton>(protocol::GetSkeleton{.clip = clip});
}

protocol::Poses Client::query(const protocol::Query& query) {
  require_capability("query");
  return call<protocol::Poses>(query);
}

std::vector<protocol::StatEntry> Client::stats() {
  require_capability("stats");
  return call<protocol::StatsReply>(protocol::StatsRequest{}).entries;
}

protocol::RigStatus Client::rig_control(protocol::RigCommand command, const std::string& token,
                                        double seek_time) {
  require_capability("rig-control");
  return call<protocol::RigStatus>(
      protocol::RigControl{.token = token, .command = command, .seek_time = seek_time});
}

protocol::RigStatus Client::rig_playback(const protocol::RigPlayback& playback) {
  require_capability("rig-playback");
  return call<protocol::RigStatus>(playback);
}

TimeSample Client::time_sample() {
  require_capability("time");
  const std::uint32_t id = send(protocol::TimeRequest{});
  Message reply = wait(id);
  const auto* time = std::get_if<protocol::TimeReply>(&reply.body);
  if (!time)
    throw ProtocolError("server answered TIME request " + std::to_string(id) + " with " +
                        type_name_of(reply.body));
  const auto received = time_receive_ns_.find(id);
  const std::uint64_t t3 = received->second;
  time_receive_ns_.erase(received);
  return {.t0 = time->client_send_ns,
          .t1 = time->server_receive_ns,
          .t2 = time->server_send_ns,
          .t3 = t3};
}

ClockSync Client::sync_clock(int samples) {
  if (samples < 1) throw std::invalid_argument("sync_clock: samples must be >= 1");
  std::vector<TimeSample> collected;
  for (int i = 0; i < samples; ++i) collected.push_back(time_sample());
  clock_ = clock_sync_from(collected);
  return clock_;
}

protocol::Subscribed Client::subscribe(const protocol::Subscribe& request, PoseCallback on_pose,
                                       SubscriptionEndCallback on_end) {
  require_capability("subscribe");
  if (request.catch_up) require_capability("catch-up");
  if (!on_pose) throw std::invalid_argument("subscribe: a pose callback is required");
  auto subscribed = call<protocol::Subscribed>(request);
  auto& entry = subscriptions_[subscribed.subscription_id];
  if (!entry) entry = std::make_shared<Subscription>();
  entry->on_pose = std::move(on_pose);
  entry->on_end = std::move(on_end);
  return subscribed;
}

protocol::Unsubscribed Client::unsubscribe(std::uint32_t subscription_id) {
  auto ended =
      call<protocol::Unsubscribed>(protocol::Unsubscribe{.subscription_id = subscription_id});
  // The caller asked to stop: frames still queued for it are not delivered.
  std::erase_if(events_, [&](const Event& event) {
    const auto* pose = std::get_if<protocol::Pose>(&event);
    return pose && pose->subscription_id == subscription_id;
  });
  if (auto found = subscriptions_.find(subscription_id); found != subscriptions_.end()) {
    const std::shared_ptr<Subscription> subscription = found->second;
    subscriptions_.erase(found);
    if (subscription->on_end) subscription->on_end(ended);
  }
  return ended;
}

bool Client::subscription_active(std::uint32_t subscription_id) const {
  return subscriptions_.contains(subscription_id);
}

std::size_t Client::poll(std::chrono::milliseconds timeout) {
  const auto deadline = detail::Clock::now() + timeout;
  std::size_t delivered = 0;
  bool handled_any = false;
  while (true) {
    while (!events_.empty()) {
      handled_any = true;
      Event event = std::move(events_.front());
      events_.pop_front();
      if (auto* pose = std::get_if<protocol::Pose>(&event)) {
        const auto found = subscriptions_.find(pose->subscription_id);
        if (found == subscriptions_.end()) continue;
        const std::shared_ptr<Subscription> subscription = found->second;
        if (subscription->on_pose) subscription->on_pose(*pose);
        ++delivered;
      } else {
        const auto& ended = std::get<protocol::Unsubscribed>(event);
        const auto found = subscriptions_.find(ended.subscription_id);
        if (found == subscriptions_.end()) continue;
        const std::shared_ptr<Subscription> subscription = found->second;
        subscriptions_.erase(found);
        if (subscription->on_end) subscription->on_end(ended);
      }
    }
    if (handled_any) return delivered;
    if (!read_one(deadline)) return 0;
  }
}

std::optional<protocol::QueryMode> query_mode_from_name(std::string_view name) noexcept {
  for (const auto mode :
       {protocol::QueryMode::raw, protocol::QueryMode::fit, protocol::QueryMode::loop})
    if (protocol::query_mode_name(mode) == name) return mode;
  return std::nullopt;
}

std::optional<protocol::PoseKind> pose_kind_from_name(std::string_view name) noexcept {
  for (const auto kind : {protocol::PoseKind::dof_values, protocol::PoseKind::local_quaternions,
                          protocol::PoseKind::world_transforms, protocol::PoseKind::world_tips})
    if (protocol::pose_kind_name(kind) == name) return kind;
  return std::nullopt;
}

}  // namespace mocap::client
