#pragma once
// One client connection's protocol state machine: frame parsing, request dispatch, bounded
// output and subscriptions, over a plain socket or TLS alike (session_stream.hpp). It reaches the
// server only through its SessionContext (session_context.hpp) and leaves who may do what to
// access_control.hpp, the STATS answer to stats_reply.hpp, CLIPS and SKELETON to clip_messages.hpp
// and QUERY to pose_service.hpp.
//
// Session members are touched only on the session's strand (the I/O thread). The exceptions:
// `output_` is shared with the stream thread under its mutex (stream_output.hpp), and the
// Subscriptions in `subscriptions_` belong to the stream thread while they are registered with
// the StreamEngine (stream_engine.hpp). Output is bounded: responses are queued until written
// and reading pauses while more than kMaxPendingResponseBytes wait, or while the session holds
// more reply bytes (QUERY answers being evaluated, queued or written) than its share
// (docs/server.md "Memory bounds"); subscription frames live in each Subscription's small
// drop-oldest queue. Every entry point (completion handler, posted task, timer) runs its body
// through contained(): an exception ends this session, never the server.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <asio/steady_timer.hpp>
#include <asio/strand.hpp>

#include "listener.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"
#include "pose_service.hpp"
#include "session_context.hpp"
#include "session_stream.hpp"
#include "stream_engine.hpp"
#include "stream_output.hpp"
#include "subscription.hpp"

namespace mocap::daemon {

inline constexpr std::size_t kMaxPendingResponseBytes = 4u * 1024u * 1024u;
inline constexpr std::size_t kMaxQueriesInFlight = 8;
// Write buffer capacity a session keeps between writes; larger ones are freed once written.
inline constexpr std::size_t kKeptWriteBufferBytes = 64u * 1024u;
// QUERYs up to this many bone samples (times x bones, x3 with velocities; 8 full poses) are
// answered on the I/O thread: a hop to the worker pool and back costs more than evaluating them.
inline constexpr std::size_t kInlineQueryBoneSamples = 8 * 31;
inline constexpr std::size_t kMaxSubscriptionsPerSession = 32;
inline constexpr std::chrono::milliseconds kLingerAfterFatal{200};
// A session ended by an internal error is closed after this even if its ERROR cannot leave.
inline constexpr std::chrono::milliseconds kCloseAfterInternalError{1000};
// How often a QUERY waiting for the server-wide reply bound checks again.
inline constexpr std::chrono::milliseconds kAdmissionRetry{10};
// Largest valid HELLO payload (SPEC.md 5.1: 64 versions and a 65535-byte client name). Before
// WELCOME a session accepts frames up to the protocol's 16 MiB but decodes only up to this.
inline constexpr std::uint32_t kLargestHelloPayload = 2 + 64 * 2 + 2 + 65535;

// The request a session entry point is serving, for the ERROR an escaped exception becomes.
// (At namespace scope: a nested struct with default member initialisers cannot be a default
// argument inside its enclosing class, which clang enforces.)
struct RequestContext {
  std::uint32_t id = 0;
  std::uint16_t type = 0;
};

class Session : public std::enable_shared_from_this<Session>, public StreamOwner {
 public:
  // `peer` names the remote side in logs (peer_of()). `context` outlives the session. With `tls`
  // the session speaks TLS with that context (a tls:// listener): the TLS handshake comes first,
  // within the handshake timeout, and the protocol runs inside it unchanged.
  Session(const SessionContext& context, StreamSocket socket, std::uint64_t id, bool is_tcp,
          std::string peer, std::shared_ptr<asio::ssl::context> tls = nullptr);
  ~Session() override;
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void start();
  // Refuses the connection: one ERROR resource_exhausted (after the TLS handshake on a TLS
  // session), then close.
  void reject(std::string reason);
  // Thread-safe: closes the session on its strand.
  void close();

  // StreamOwner, called on the stream thread: each posts to the strand.
  void stream_output_waiting() override;
  void stream_ended(std::uint32_t subscription_id, std::string error) override;
  void stream_connection_lost() override;

 private:
  using SubscriptionMap = std::map<std::uint32_t, std::shared_ptr<StreamEntry>>;
  // The request being served, named in the ERROR internal an exception turns into.
  // A QUERY for the worker pool that did not fit the reply bounds yet; reading is paused.
  struct WaitingQuery {
    std::uint32_t request_id = 0;
    protocol::Query query;
    std::shared_ptr<const motion::Clip> clip;
    std::size_t reply_bytes = 0;
  };

  // Runs one entry point's body; an exception is logged with the session id and ends this
  // session (ERROR internal for `context` when it can still send, then close).
  template <typename Body>
  void contained(const char* entry, Body&& body, RequestContext context = {}) noexcept;
  void end_after_exception(const char* entry, std::string_view what) noexcept;
  // Posts `body` to the strand, contained.
  template <typename Body>
  void post_contained(const char* entry, Body body, RequestContext context = {});

  // The TLS handshake of a TLS session, then `then` on the strand; a failure is logged with the
  // peer and OpenSSL's reason and closes only this session.
  template <typename Then>
  void begin(Then then);
  void read_more();
  void on_read(const asio::error_code& ec, std::size_t size);
  void process_input(std::span<const std::byte> input);
  void process_frames(std::span<const std::byte> input);
  bool must_pause_input() const noexcept;
  // A frame over the decode limit (only before WELCOME): skipped, answered with an ERROR.
  void refuse_oversized_before_welcome(std::uint32_t request_id,
                                       const protocol::ParseResult& result);
  void handle(const protocol::Message& message);
  void handle_hello(std::uint32_t request_id, const protocol::Hello& hello);
  const ClipSet& clip_set();  // the current clip set (clip_set_ refreshed when a reload swapped it)
  // The clip a request of `type` names in its `clip` field, looked up in clip_set() (the one
  // way a session finds a clip); nullptr once an ERROR unknown_clip has answered. The pointer
  // is the set's own: valid until clip_set() is called again.
  const std::shared_ptr<const motion::Clip>* find_clip(std::uint32_t request_id,
                                                       protocol::MessageType type,
                                                       const std::string& name);
  // Who a control request of `type` needing `needed` acts as (its token's credential when that
  // raises the session's role, access_control.hpp); nullopt once ERROR unauthorized has
  // answered (late for a wrong token past the free ones) and the refusal is in the audit log.
  // `request` names it there ("RIG_CONTROL arm").
  std::optional<Principal> authorized(std::uint32_t request_id, protocol::MessageType type,
                                      Role needed, const std::string& presented_token,
                                      const std::string& request);
  // Whether this session's role allows a request without a token field; false once ERROR
  // unauthorized has answered.
  bool role_allows(std::uint32_t request_id, protocol::MessageType type);
  // ERROR unauthorized after `delay`; reading pauses until it has gone (the answers stay in
  // request order, and only this session waits).
  void refuse_later(std::uint32_t request_id, protocol::MessageType type, std::string text,
                    std::chrono::milliseconds delay);
  void handle_query(std::uint32_t request_id, const protocol::Query& query);
  // Hands a QUERY to the worker pool with `reply_bytes` reserved until its answer is written.
  void start_worker_query(WaitingQuery job);
  void finish_worker_query(std::uint32_t request_id, std::size_t reply_bytes,
                           std::vector<std::byte>&& frame, std::optional<RequestError> error);
  // Whether a reply of `bytes` more fits the session's and the server's bounds now.
  bool reply_fits(std::size_t bytes) const noexcept;
  // Starts the waiting QUERY when it fits; false while it still waits (a retry is armed).
  bool start_waiting_query();
  // QUERY answers being evaluated plus answers queued and being written.
  std::size_t reply_bytes_held() const noexcept;
  // Tells the server how many reply bytes this session holds now (0 once closed).
  void report_reply_bytes() noexcept;
  void handle_subscribe(std::uint32_t request_id, const protocol::Subscribe& request);
  void handle_unsubscribe(std::uint32_t request_id, const protocol::Unsubscribe& request);
  void handle_stats(std::uint32_t request_id);
  void handle_reload(std::uint32_t request_id, const protocol::Reload& request);
  // The rig for a RIG_CONTROL or RIG_PLAYBACK (`capability` names it in WELCOME), or nullptr
  // once an ERROR unsupported has answered.
  RigDriver* attached_rig(std::uint32_t request_id, protocol::MessageType type,
                          std::string_view capability);
  // What the rig thread calls with a request's result: posts RIG_STATUS (`answered`) or the
  // ERROR to the strand (as `entry`).
  // `who` and `request` go to the audit line of the result.
  RigDriver::Done rig_answer(std::uint32_t request_id, protocol::MessageType type,
                             protocol::RigCommand answered, const char* entry, Principal who,
                             std::string request);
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

  const SessionContext& context_;
  SessionStream stream_;
  asio::strand<asio::any_io_executor> strand_;
  asio::steady_timer deadline_;
  asio::steady_timer linger_;
  asio::steady_timer admission_retry_;
  asio::steady_timer refusal_delay_;  // a wrong token's late ERROR (refuse_later)
  std::uint64_t id_;
  bool is_tcp_;
  std::string peer_;
  Principal principal_;  // the session's role: its client certificate's, else anonymous
  RequestContext current_request_;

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
  bool refusal_pending_ = false;  // refuse_later's timer is armed
  bool handshaken_ = false;
  // The version HELLO/WELCOME agreed on: the layout every answer is encoded in, and parser_'s
  // for the client's frames after HELLO (SPEC.md 7).
  std::uint16_t version_ = protocol::kProtocolVersion;
  bool tls_established_ = false;  // a plain session, or the TLS handshake is done
  bool failing_ = false;          // a fatal ERROR is on its way; then linger and close
  bool closed_ = false;

  SubscriptionMap subscriptions_;
  std::uint32_t next_subscription_id_ = 1;
  std::size_t queries_in_flight_ = 0;
  std::size_t query_reply_bytes_ = 0;     // reserved for the worker QUERYs in flight
  std::size_t writing_bytes_ = 0;         // in the Asio write in flight
  std::size_t reported_reply_bytes_ = 0;  // this session's part of the server's total
  std::optional<WaitingQuery> waiting_query_;
  QueryScratch query_scratch_;  // inline QUERYs
  // The clip set of the last request that read one, kept while the store's generation says it
  // is current, so a QUERY takes neither the store's lock nor a reference count. Held until
  // the next such request.
  std::shared_ptr<const ClipSet> clip_set_;
  std::uint64_t clip_set_generation_ = 0;
  bool deferring_flush_ = false;  // while parsing one read: answers go out in one write
};

}  // namespace mocap::daemon
