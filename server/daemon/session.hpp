#pragma once
// One client connection: frame parsing, request dispatch, bounded output and subscriptions.
//
// Session members are touched only on the session's strand (the I/O thread). The exceptions:
// `output_` is shared with the stream thread under its mutex (stream_output.hpp), and the
// Subscriptions in `subscriptions_` belong to the stream thread while they are registered with
// the StreamEngine (stream_engine.hpp). Output is bounded: responses are queued until written
// and reading pauses while more than kMaxPendingResponseBytes wait; subscription frames live in
// each Subscription's small drop-oldest queue.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include <asio/steady_timer.hpp>
#include <asio/strand.hpp>

#include "listener.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"
#include "stream_engine.hpp"
#include "stream_output.hpp"
#include "subscription.hpp"

namespace mocap::daemon {

class Server;

inline constexpr std::size_t kMaxPendingResponseBytes = 4u * 1024u * 1024u;
inline constexpr std::size_t kMaxQueriesInFlight = 8;
// Write buffer capacity a session keeps between writes; larger ones are freed once written.
inline constexpr std::size_t kKeptWriteBufferBytes = 64u * 1024u;
// QUERYs up to this many bone samples (times x bones, x3 with velocities; 8 full poses) are
// answered on the I/O thread: a hop to the worker pool and back costs more than evaluating them.
inline constexpr std::size_t kInlineQueryBoneSamples = 8 * 31;
inline constexpr std::size_t kMaxSubscriptionsPerSession = 32;
inline constexpr std::chrono::milliseconds kLingerAfterFatal{200};

class Session : public std::enable_shared_from_this<Session>, public StreamOwner {
 public:
  Session(Server& server, StreamSocket socket, std::uint64_t id, bool is_tcp);
  ~Session() override;
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void start();
  // Refuses the connection: one ERROR resource_exhausted, then close.
  void reject(std::string reason);
  // Thread-safe: closes the session on its strand.
  void close();

  // StreamOwner, called on the stream thread: each posts to the strand.
  void stream_output_waiting() override;
  void stream_ended(std::uint32_t subscription_id, std::string error) override;
  void stream_connection_lost() override;

 private:
  using SubscriptionMap = std::map<std::uint32_t, std::shared_ptr<StreamEntry>>;

  void read_more();
  void on_read(const asio::error_code& ec, std::size_t size);
  void process_input(std::span<const std::byte> input);
  void process_frames(std::span<const std::byte> input);
  bool must_pause_input() const noexcept;
  void handle(const protocol::Message& message);
  void handle_hello(std::uint32_t request_id, const protocol::Hello& hello);
  const ClipSet& clip_set();  // the current clip set (clip_set_ refreshed when a reload swapped it)
  void handle_query(std::uint32_t request_id, const protocol::Query& query);
  void handle_subscribe(std::uint32_t request_id, const protocol::Subscribe& request);
  void handle_unsubscribe(std::uint32_t request_id, const protocol::Unsubscribe& request);
  void handle_stats(std::uint32_t request_id);
  void handle_reload(std::uint32_t request_id, const protocol::Reload& request);
  void handle_rig_control(std::uint32_t request_id, const protocol::RigControl& request);
  void handle_rig_playback(std::uint32_t request_id, const protocol::RigPlayback& request);

  void send(std::uint32_t request_id, protocol::Body body);
  void send_frame(std::span<const std::byte> frame);
  // Only while nothing is pending: the frame becomes the pending output.
  void send_frame_owned(std::vector<std::byte>&& frame);
  void send_error(std::uint32_t request_id, protocol::ErrorCode code, std::uint16_t failed_type,
                  std::string text);
  // ERROR, then a short linger and close; nothing further is read.
  void fail(std::uint32_t request_id, protocol::ErrorCode code, std::uint16_t failed_type,
            std::string text);
  void flush();
  // flush() with the output lock held and the output idle; releases the lock.
  void flush_locked(std::unique_lock<std::mutex>& lock);
  // Writes write_buffer_ from `offset` with Asio; output_->busy is set.
  void start_async_write(std::size_t offset);
  // Writes what the stream thread handed off (SessionOutput::handoff).
  void write_handoff();
  void on_written(const asio::error_code& ec);
  void resume_reading_if_drained();

  // Unregisters every stream (the stream thread lets go of them) and forgets them.
  void drop_subscriptions();
  // Queues the stream's remaining frames and UNSUBSCRIBED (id of `request_id`), then drops it.
  void end_subscription(SubscriptionMap::iterator it, std::uint32_t request_id);

  void arm_deadline();
  void on_deadline();
  void linger_then_close();
  void do_close();

  Server& server_;
  StreamSocket socket_;
  asio::strand<asio::any_io_executor> strand_;
  asio::steady_timer deadline_;
  asio::steady_timer linger_;
  std::uint64_t id_;
  bool is_tcp_;
  std::string peer_;

  protocol::FrameParser parser_;
  protocol::Message message_;
  std::array<std::byte, 64 * 1024> read_buffer_{};
  std::vector<std::byte> unparsed_;  // input held back while paused
  std::uint64_t read_time_ns_ = 0;
  std::chrono::steady_clock::time_point connected_at_;
  std::chrono::steady_clock::time_point last_activity_;

  // Encoded answers waiting for the next write (inline QUERYs encode straight into it); swapped
  // with write_buffer_ when a write starts, so neither is copied. An Asio write in flight is
  // output_->busy.
  std::vector<std::byte> pending_;
  std::vector<std::byte> write_buffer_;
  std::shared_ptr<SessionOutput> output_;
  bool read_paused_ = false;
  bool handshaken_ = false;
  bool failing_ = false;  // a fatal ERROR is on its way; then linger and close
  bool closed_ = false;

  SubscriptionMap subscriptions_;
  std::uint32_t next_subscription_id_ = 1;
  std::size_t queries_in_flight_ = 0;
  QueryScratch query_scratch_;  // inline QUERYs
  // The clip set of the last QUERY, kept while the store's generation says it is current, so a
  // QUERY takes neither the store's lock nor a reference count. Held until the next QUERY.
  std::shared_ptr<const ClipSet> clip_set_;
  std::uint64_t clip_set_generation_ = 0;
  bool deferring_flush_ = false;  // while parsing one read: answers go out in one write
};

}  // namespace mocap::daemon
