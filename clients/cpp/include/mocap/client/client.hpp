#pragma once
// A blocking client of mocapd's pose protocol (protocol/SPEC.md) over TCP, TLS (a tls://
// endpoint) or a Unix socket.
//
// Threading: a Client owns no thread and is not thread-safe; use one per thread (mocapctl bench
// opens one per connection). Every call blocks for at most ClientOptions::timeout.
// Subscriptions: POSE frames are delivered to their callback from poll(), on the caller's
// thread. Frames that arrive while another call waits for its reply are queued (at most
// ClientOptions::max_queued_poses, oldest dropped first) and delivered by the next poll().
// Pipelining: send() returns the request id without waiting; wait() later returns that reply
// whatever order the server answers in. ERROR replies throw ServerError (code, id, text).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "mocap/client/clock_sync.hpp"
#include "mocap/client/endpoint.hpp"
#include "mocap/client/errors.hpp"
#include "mocap/net/tls_client.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::client {

namespace detail {
class FrameChannel;
}

struct ClientOptions {
  std::string client_name = "mocap-client-cpp/0.1";
  // Most preferred first. A version 1 server lists clips without their loop windows
  // (ClipInfo::loop first_frame, last_frame and transition_s are then 0).
  std::vector<std::uint16_t> versions{protocol::kProtocolVersion, protocol::kOldestProtocolVersion};
  std::chrono::milliseconds timeout{5000};  // connect and each request
  std::size_t max_queued_poses = 4096;
  // For a tls:// endpoint (Endpoint::tls): the CA the server's certificate must chain to, the
  // client certificate and key for a server that asks for one, the name to check the server's
  // certificate for (mocap/net/tls_client.hpp). Unused for other endpoints.
  net::TlsClientOptions tls;
};

using PoseCallback = std::function<void(const protocol::Pose&)>;
// Called once when a subscription ends (UNSUBSCRIBED, whoever asked for it).
using SubscriptionEndCallback = std::function<void(const protocol::Unsubscribed&)>;

class Client {
 public:
  // Connects and performs the HELLO handshake. Throws ConnectionError, ServerError
  // (e.g. unsupported_version) or ProtocolError.
  Client(const Endpoint& endpoint, ClientOptions options = {});
  ~Client();
  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;

  const protocol::Welcome& welcome() const noexcept { return welcome_; }
  std::uint16_t version() const noexcept { return welcome_.version; }
  bool has_capability(std::string_view name) const;
  const Endpoint& endpoint() const noexcept { return endpoint_; }

  std::vector<protocol::ClipInfo> list_clips();
  protocol::Skeleton get_skeleton(const std::string& clip);
  protocol::Poses query(const protocol::Query& query);
  std::vector<protocol::StatEntry> stats();
  // RIG_CONTROL (capability rig-control): the rig state after the command. `token` is the
  // server's auth token (an e-stop is accepted without one).
  protocol::RigStatus rig_control(protocol::RigCommand command, const std::string& token = {},
                                  double seek_time = 0.0);
  // RIG_PLAYBACK (capability rig-playback): what the rig plays (clip, mode, speed, loop),
  // from time 0; refused while it is playing. Answered with command `select`.
  protocol::RigStatus rig_playback(const protocol::RigPlayback& playback);

  // One TIME exchange, and `samples` of them reduced to the minimum-delay estimate.
  TimeSample time_sample();
  ClockSync sync_clock(int samples = 8);
  // Result of the last sync_clock() (offset 0 before the first).
  const ClockSync& clock() const noexcept { return clock_; }
  std::int64_t server_to_local(std::uint64_t server_ns) const noexcept {
    return clock_.server_to_local(server_ns);
  }

  // Starts a stream; frames go to on_pose from poll(). Returns SUBSCRIBED (id, actual rate).
  protocol::Subscribed subscribe(const protocol::Subscribe& request, PoseCallback on_pose,
                                 SubscriptionEndCallback on_end = {});
  protocol::Unsubscribed unsubscribe(std::uint32_t subscription_id);
  bool subscription_active(std::uint32_t subscription_id) const;
  // Delivers queued frames and stream ends, reading for up to `timeout` until there is at least
  // one. Returns the number of POSE frames delivered (0 on timeout or when only a stream ended).
  std::size_t poll(std::chrono::milliseconds timeout);
  // Frames the client itself dropped because poll() was not called often enough.
  std::uint64_t client_dropped_poses() const noexcept { return client_dropped_; }

  // Pipelining: send without waiting, then collect by id.
  std::uint32_t send(protocol::Body request);
  std::vector<std::uint32_t> send_batch(std::vector<protocol::Body> requests);
  // The reply to `request_id` (ERROR -> ServerError). Waits at most the client timeout.
  protocol::Message wait(std::uint32_t request_id);

  // Steady-clock nanoseconds, the clock TIME requests are stamped with.
  static std::int64_t local_now_ns() noexcept;

 private:
  struct Subscription {
    PoseCallback on_pose;
    SubscriptionEndCallback on_end;
  };
  // What poll() hands out, in arrival order: frames, then a server-side end of the stream.
  using Event = std::variant<protocol::Pose, protocol::Unsubscribed>;

  void handshake();
  std::uint32_t next_request_id() noexcept;
  // Reads one message (or times out at `deadline`) and files it: replies by id, POSE frames to
  // the queue. Returns false on timeout.
  bool read_one(std::chrono::steady_clock::time_point deadline);
  void file_message(protocol::Message&& message);
  void require_capability(std::string_view name) const;
  void queue_event(Event&& event);
  template <typename Reply>
  Reply call(protocol::Body request);

  Endpoint endpoint_;
  ClientOptions options_;
  std::unique_ptr<detail::FrameChannel> channel_;
  protocol::Welcome welcome_;
  std::uint32_t last_request_id_ = 0;
  std::map<std::uint32_t, protocol::Message> replies_;      // arrived, not yet collected
  std::map<std::uint32_t, std::uint64_t> time_receive_ns_;  // TIME request id -> t3
  std::set<std::uint32_t> pending_;                         // sent, not yet answered
  // shared_ptr: a callback may unsubscribe (erasing its entry) while it runs.
  std::map<std::uint32_t, std::shared_ptr<Subscription>> subscriptions_;
  std::deque<Event> events_;
  std::uint64_t client_dropped_ = 0;
  ClockSync clock_;
};

// "mode" / "kind" names as in SPEC.md ("raw", "world_tips"); nullopt for anything else.
std::optional<protocol::QueryMode> query_mode_from_name(std::string_view name) noexcept;
std::optional<protocol::PoseKind> pose_kind_from_name(std::string_view name) noexcept;

}  // namespace mocap::client
