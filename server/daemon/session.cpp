#include "session.hpp"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <asio/bind_executor.hpp>
#include <asio/dispatch.hpp>
#include <asio/post.hpp>
#include <asio/write.hpp>

#include "authorization.hpp"
#include "clip_messages.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/text.hpp"
#include "pose_service.hpp"
#include "server_name.hpp"
#include "stats_reply.hpp"
#include "tls_context.hpp"

namespace mocap::daemon {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;

// "1, 2": the versions unsupported_version names (SPEC.md 5.1).
std::string supported_versions_text() {
  std::string out;
  for (std::uint16_t v = protocol::kOldestProtocolVersion; v <= protocol::kProtocolVersion; ++v)
    out += (out.empty() ? "" : ", ") + std::to_string(v);
  return out;
}

std::uint16_t code_of(MessageType type) { return static_cast<std::uint16_t>(type); }

bool sent_by_clients(MessageType type) {
  switch (type) {
    case MessageType::hello:
    case MessageType::list_clips:
    case MessageType::get_skeleton:
    case MessageType::query:
    case MessageType::subscribe:
    case MessageType::unsubscribe:
    case MessageType::time_request:
    case MessageType::stats_request:
    case MessageType::reload:
    case MessageType::rig_control:
    case MessageType::rig_playback:
      return true;
    default:
      return false;
  }
}

std::string_view wire_name(MessageType type) { return protocol::message_type_name(type); }

// A client's name as quoted in an ERROR: whole when short, else its start and its size.
std::string quoted_name(const std::string& name) {
  constexpr std::size_t kQuotedBytes = 200;
  if (name.size() <= kQuotedBytes) return fmt::format("\"{}\"", name);
  return fmt::format("\"{}\" ({} bytes)", protocol::wire_safe_text(name, kQuotedBytes),
                     name.size());
}

// Encoded size of the POSES frame answering `times` poses of `layout` (SPEC.md 5.9: layout,
// time count, then per time its clip time and values), capped at the largest frame: a larger
// answer is refused with a short ERROR instead.
std::size_t poses_frame_bytes(const protocol::PoseLayout& layout, std::size_t times) {
  const std::size_t payload = protocol::poses_payload_size(protocol::view_of(layout), times);
  return protocol::kHeaderSize + std::min<std::size_t>(payload, protocol::kMaxPayloadSize);
}

}  // namespace

// ------------------------------------------------------------------------------ containment

template <typename Body>
void Session::contained(const char* entry, Body&& body, RequestContext context) noexcept {
  current_request_ = context;
  try {
    body();
  } catch (const std::exception& e) {
    end_after_exception(entry, e.what());
  } catch (...) {
    end_after_exception(entry, "an exception that is not a std::exception");
  }
  current_request_ = {};
}

void Session::end_after_exception(const char* entry, std::string_view what) noexcept {
  try {
    spdlog::error("session {} ({}): internal error in {}: {}; closing the session", id_, peer_,
                  entry, what);
    deferring_flush_ = false;
    if (closed_) return;
    if (!failing_)
      fail(current_request_.id, ErrorCode::internal, current_request_.type,
           fmt::format("internal server error in {}: {}; closing the connection", entry, what));
    // fail() closes once the ERROR is written; a session whose output is stuck is closed anyway.
    if (!closed_) {
      deadline_.expires_after(kCloseAfterInternalError);
      deadline_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
        if (!ec) self->contained("close", [&] { self->do_close(); });
      });
    }
  } catch (...) {
    try {
      do_close();
    } catch (...) {
      // Nothing more can be done for this session; the server goes on.
    }
  }
}

template <typename Body>
void Session::post_contained(const char* entry, Body body, RequestContext context) {
  try {
    asio::post(strand_, [self = shared_from_this(), entry, body = std::move(body),
                         context]() mutable { self->contained(entry, body, context); });
  } catch (const std::exception& e) {
    // Called from worker, stream and rig threads too: nothing may escape into them.
    spdlog::error("session {}: cannot post {}: {}", id_, entry, e.what());
  }
}

Session::Session(const SessionContext& context, StreamSocket socket, std::uint64_t id, bool is_tcp,
                 std::string peer, std::shared_ptr<asio::ssl::context> tls)
    : context_(context),
      stream_(std::move(socket), std::move(tls)),
      strand_(asio::make_strand(stream_.socket().get_executor())),
      deadline_(strand_),
      linger_(strand_),
      admission_retry_(strand_),
      refusal_delay_(strand_),
      id_(id),
      is_tcp_(is_tcp),
      peer_(std::move(peer)),
      principal_(context.access.session_principal({})),
      parser_(protocol::kMaxPayloadSize),
      connected_at_(std::chrono::steady_clock::now()),
      last_activity_(connected_at_),
      output_(std::make_shared<SessionOutput>(stream_.direct_send_fd())),
      tls_established_(!stream_.is_tls()) {
  // Until WELCOME any frame up to the protocol's 16 MiB is accepted (SPEC.md 2), whatever
  // max_frame_size says, but only one the size of a HELLO is decoded: a larger one is skipped
  // unread, so a peer that has not said HELLO pins at most that much memory.
  parser_.set_limits(protocol::kMaxPayloadSize, kLargestHelloPayload);
  if (is_tcp_) {
    // POSE streams are small latency-sensitive frames (SPEC.md section 1).
    const int on = 1;
    ::setsockopt(stream_.socket().native_handle(), IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
  }
}

Session::~Session() {
  // do_close has normally done this; a stream still registered then stops at its next tick.
  const std::lock_guard lock(output_->mutex);
  output_->closed = true;
}

template <typename Then>
void Session::begin(Then then) {
  // The handshake deadline (armed by the caller) covers the TLS handshake too.
  if (tls_established_) {
    then();
    return;
  }
  stream_.async_handshake(asio::bind_executor(
      strand_,
      [self = shared_from_this(), then = std::move(then)](const asio::error_code& ec) mutable {
        self->contained("TLS handshake", [&] {
          if (self->closed_) return;
          if (ec) {
            ++self->context_.stats.tls_handshake_failures;
            spdlog::warn("session {}: TLS handshake with {} failed: {}", self->id_, self->peer_,
                         tls_failure_text(ec, self->stream_.ssl()));
            self->do_close();
            return;
          }
          self->tls_established_ = true;
          ++self->context_.stats.tls_handshakes;
          self->principal_ = self->context_.access.session_principal(
              verified_certificate_identities(self->stream_.ssl()));
          spdlog::debug("session {}: TLS established with {} (credential {}, role {})", self->id_,
                        self->peer_, self->principal_.credential, role_name(self->principal_.role));
          then();
        });
      }));
}

void Session::start() {
  asio::dispatch(strand_, [self = shared_from_this()] {
    self->contained("start", [&] {
      spdlog::debug("session {}: connected from {}{}", self->id_, self->peer_,
                    self->stream_.is_tls() ? " (TLS)" : "");
      self->arm_deadline();
      self->begin([session = self.get()] { session->read_more(); });
    });
  });
}

void Session::reject(std::string reason) {
  asio::dispatch(strand_, [self = shared_from_this(), reason = std::move(reason)]() mutable {
    self->contained("refusal", [&] {
      if (!self->tls_established_) self->arm_deadline();  // bounds the TLS handshake
      self->begin([session = self.get(), reason = std::move(reason)]() mutable {
        // Sent before any HELLO, with request id 0 (SPEC.md 2.2).
        session->fail(0, ErrorCode::resource_exhausted, 0, std::move(reason));
      });
    });
  });
}

void Session::close() {
  post_contained("close", [this] { do_close(); });
}

void Session::stream_output_waiting() {
  post_contained("stream output", [this] { write_handoff(); });
}

void Session::stream_ended(std::uint32_t subscription_id, std::string error) {
  post_contained("stream end", [this, subscription_id, error = std::move(error)] {
    if (closed_ || failing_) return;
    const auto it = subscriptions_.find(subscription_id);
    if (it == subscriptions_.end()) return;  // UNSUBSCRIBE got there first
    const std::uint32_t request_id = it->second->stream->request_id();
    current_request_ = {request_id, code_of(MessageType::subscribe)};
    end_subscription(it, request_id);
    if (!error.empty())
      send_error(request_id, ErrorCode::internal, code_of(MessageType::subscribe),
                 fmt::format("SUBSCRIBE: subscription {} stopped: {}", subscription_id, error));
  });
}

void Session::stream_connection_lost() {
  post_contained("stream write", [this] {
    spdlog::debug("session {}: write failed while streaming", id_);
    do_close();
  });
}

// ---------------------------------------------------------------------------------- reading

void Session::read_more() {
  if (closed_ || failing_) return;
  stream_.async_read_some(
      asio::buffer(read_buffer_),
      asio::bind_executor(
          strand_, [self = shared_from_this()](const asio::error_code& ec, std::size_t size) {
            self->contained("read", [&] { self->on_read(ec, size); });
          }));
}

void Session::on_read(const asio::error_code& ec, std::size_t size) {
  if (closed_ || failing_) return;
  if (ec) {
    if (ec != asio::error::operation_aborted)
      spdlog::debug("session {}: {}", id_,
                    ec == asio::error::eof || ec == asio::ssl::error::stream_truncated
                        ? "closed by peer"
                    : stream_.is_tls() ? tls_failure_text(ec, stream_.ssl())
                                       : ec.message());
    do_close();
    return;
  }
  read_time_ns_ = monotonic_ns(SteadyClock::now());
  last_activity_ = std::chrono::steady_clock::now();
  process_input(std::span<const std::byte>(read_buffer_.data(), size));
}

bool Session::must_pause_input() const noexcept {
  return pending_.size() > kMaxPendingResponseBytes || queries_in_flight_ >= kMaxQueriesInFlight ||
         waiting_query_.has_value() || refusal_pending_ ||
         reply_bytes_held() >= context_.config.max_reply_bytes_per_session;
}

void Session::process_input(std::span<const std::byte> input) {
  // Answers to a pipelined burst leave in one write instead of one send per request.
  deferring_flush_ = true;
  process_frames(input);
  deferring_flush_ = false;
  flush();
}

void Session::process_frames(std::span<const std::byte> input) {
  while (!input.empty() && !closed_ && !failing_) {
    if (must_pause_input()) {
      // Back-pressure: keep the rest for later instead of refusing pipelined requests.
      unparsed_.assign(input.begin(), input.end());
      read_paused_ = true;
      return;
    }
    const protocol::ParseResult result = parser_.parse(input, message_);
    if (result.status == protocol::ParseStatus::need_more) break;
    input = input.subspan(result.consumed);
    ++context_.stats.requests;
    if (result.status == protocol::ParseStatus::complete) {
      current_request_ = {message_.request_id, code_of(protocol::message_type(message_.body))};
      handle(message_);
      current_request_ = {};
      continue;
    }
    const std::uint32_t request_id =
        result.error == ErrorCode::bad_magic || !result.header_valid ? 0 : result.header.request_id;
    const std::uint16_t failed_type = result.header_valid ? result.header.type_code : 0;
    if (!result.recoverable) {
      spdlog::debug("session {}: fatal framing error: {}", id_, result.reason);
      fail(request_id, result.error, failed_type, result.reason);
      return;
    }
    if (result.oversized)
      refuse_oversized_before_welcome(request_id, result);
    else
      send_error(request_id, result.error, failed_type, result.reason);
  }
  if (closed_ || failing_) return;
  if (must_pause_input())
    read_paused_ = true;  // resume once the client has read its answers
  else
    read_more();
}

void Session::refuse_oversized_before_welcome(std::uint32_t request_id,
                                              const protocol::ParseResult& result) {
  // Only before WELCOME is the decode limit below the size limit (see the constructor).
  const std::uint16_t type_code = result.header.type_code;
  const auto type = protocol::message_type_from_code(type_code);
  if (type == MessageType::hello)
    send_error(request_id, ErrorCode::malformed_payload, type_code,
               fmt::format("HELLO: payload of {} bytes is larger than any valid HELLO (at most {} "
                           "bytes); it was skipped unread",
                           result.header.payload_size, kLargestHelloPayload));
  else
    send_error(request_id, ErrorCode::handshake_required, type_code,
               fmt::format("{} before HELLO: send HELLO first (its {}-byte payload was skipped "
                           "unread)",
                           type ? wire_name(*type) : "frame", result.header.payload_size));
}

void Session::resume_reading_if_drained() {
  if (!read_paused_ || closed_ || failing_) return;
  if (!start_waiting_query() || must_pause_input()) return;
  read_paused_ = false;
  std::vector<std::byte> pending = std::move(unparsed_);
  unparsed_.clear();
  if (pending.empty())
    read_more();
  else
    process_input(pending);  // pauses again or issues the next read itself
}

// ---------------------------------------------------------------------------------- dispatch

void Session::handle(const protocol::Message& message) {
  const MessageType type = protocol::message_type(message.body);
  const std::uint32_t id = message.request_id;
  if (type == MessageType::error) {
    const auto& error = std::get<protocol::Error>(message.body);
    spdlog::debug("session {}: client sent ERROR {}: {}", id_, static_cast<int>(error.code),
                  error.text);
    return;  // never answer an ERROR with an ERROR
  }
  if (!sent_by_clients(type)) {
    send_error(id, ErrorCode::unexpected_message, code_of(type),
               fmt::format("{} is sent by the server, not by clients", wire_name(type)));
    return;
  }
  if (type == MessageType::hello) {
    handle_hello(id, std::get<protocol::Hello>(message.body));
    return;
  }
  if (!handshaken_) {
    send_error(id, ErrorCode::handshake_required, code_of(type),
               fmt::format("{} before HELLO: send HELLO first", wire_name(type)));
    return;
  }
  if (!role_allows(id, type)) return;
  switch (type) {
    case MessageType::list_clips:
      send(id, clip_list(clip_set()));
      break;
    case MessageType::get_skeleton:
      if (const auto* clip =
              find_clip(id, type, std::get<protocol::GetSkeleton>(message.body).clip))
        send(id, skeleton_message(**clip));
      break;
    case MessageType::query:
      handle_query(id, std::get<protocol::Query>(message.body));
      break;
    case MessageType::subscribe:
      handle_subscribe(id, std::get<protocol::Subscribe>(message.body));
      break;
    case MessageType::unsubscribe:
      handle_unsubscribe(id, std::get<protocol::Unsubscribe>(message.body));
      break;
    case MessageType::time_request: {
      protocol::TimeReply reply;
      reply.client_send_ns = std::get<protocol::TimeRequest>(message.body).client_send_ns;
      reply.server_receive_ns = read_time_ns_;
      reply.server_send_ns = std::max(read_time_ns_, monotonic_ns(SteadyClock::now()));
      send(id, reply);
      break;
    }
    case MessageType::stats_request:
      handle_stats(id);
      break;
    case MessageType::reload:
      handle_reload(id, std::get<protocol::Reload>(message.body));
      break;
    case MessageType::rig_control:
      handle_rig_control(id, std::get<protocol::RigControl>(message.body));
      break;
    case MessageType::rig_playback:
      handle_rig_playback(id, std::get<protocol::RigPlayback>(message.body));
      break;
    default:
      send_error(id, ErrorCode::internal, code_of(type),
                 fmt::format("{}: no handler (server bug)", wire_name(type)));
  }
}

void Session::handle_hello(std::uint32_t request_id, const protocol::Hello& hello) {
  if (handshaken_) {
    send_error(request_id, ErrorCode::unexpected_message, code_of(MessageType::hello),
               "HELLO: the handshake is already done on this connection");
    return;
  }
  // The client's most preferred version that the server speaks (SPEC.md 5.1).
  const auto chosen =
      std::find_if(hello.versions.begin(), hello.versions.end(), protocol::is_known_version);
  if (chosen == hello.versions.end()) {
    fail(request_id, ErrorCode::unsupported_version, code_of(MessageType::hello),
         fmt::format("server speaks versions {}", supported_versions_text()));
    return;
  }
  handshaken_ = true;
  version_ = *chosen;
  // The client's later frames are in the negotiated version's layouts too (SPEC.md 7). No
  // request differs between versions, but a server-only message a client sends (a version 1
  // CLIPS) must decode in its own layout to be answered unexpected_message, not malformed.
  parser_.set_version(version_);
  // From the next frame on, the limit WELCOME announces (SPEC.md 2).
  parser_.set_limits(context_.config.max_frame_size, context_.config.max_frame_size);
  spdlog::debug("session {}: HELLO from \"{}\"", id_, hello.client_name);
  protocol::Welcome welcome;
  welcome.version = version_;
  welcome.max_payload_size = context_.config.max_frame_size;
  welcome.server_name = kServerName;
  welcome.capabilities = {"query", "subscribe", "catch-up", "time", "stats", "reload"};
  if (context_.rig != nullptr) {
    welcome.capabilities.push_back("rig-control");
    welcome.capabilities.push_back("rig-playback");
  }
  send(request_id, std::move(welcome));
}

const ClipSet& Session::clip_set() {
  const std::uint64_t generation = context_.clips.generation();
  if (!clip_set_ || generation != clip_set_generation_) {
    clip_set_ = context_.clips.load();  // may be newer than `generation`: then looked up again
    clip_set_generation_ = generation;
  }
  return *clip_set_;
}

const std::shared_ptr<const motion::Clip>* Session::find_clip(std::uint32_t request_id,
                                                              MessageType type,
                                                              const std::string& name) {
  const std::shared_ptr<const motion::Clip>* clip = clip_set().lookup(name);
  if (!clip)
    send_error(request_id, ErrorCode::unknown_clip, code_of(type),
               fmt::format("{}.clip: no clip named {}", wire_name(type), quoted_name(name)));
  return clip;
}

bool Session::role_allows(std::uint32_t request_id, MessageType type) {
  // The control requests judge their tokens in their handlers.
  if (type == MessageType::reload || type == MessageType::rig_control ||
      type == MessageType::rig_playback)
    return true;
  const Role needed = role_needed(type, protocol::RigCommand::estop);
  if (principal_.role >= needed) return true;
  ++context_.stats.auth_refused;
  send_error(request_id, ErrorCode::unauthorized, code_of(type),
             role_refusal_text(wire_name(type), needed, principal_.role));
  return false;
}

std::optional<Principal> Session::authorized(std::uint32_t request_id, MessageType type,
                                             Role needed, const std::string& presented_token,
                                             const std::string& request) {
  if (needed == Role::none) return principal_;  // an e-stop: anyone connected, any token
  AccessControl& access = context_.access;
  const AccessVerdict verdict = access.judge(needed, principal_, presented_token);
  if (verdict.allowed) return verdict.principal;
  ++context_.stats.auth_refused;
  const std::string role_text = role_refusal_text(request, needed, verdict.principal.role);
  if (!verdict.wrong_token) {
    audit_log(peer_, verdict.principal, request,
              fmt::format("refused: needs role {}", role_name(needed)));
    send_error(request_id, ErrorCode::unauthorized, code_of(type), role_text);
    return std::nullopt;
  }
  ++context_.stats.auth_failures;
  spdlog::warn("session {}: {} with a wrong token refused", id_, request);
  audit_log(peer_, verdict.principal, request, "refused: wrong token");
  std::string text = fmt::format("{} ({})", token_refusal_text(type), role_text);
  const std::chrono::milliseconds delay =
      access.throttle().record_failure(peer_, std::chrono::steady_clock::now());
  if (delay.count() > 0) {
    ++context_.stats.auth_delayed;
    refuse_later(request_id, type, std::move(text), delay);
  } else {
    send_error(request_id, ErrorCode::unauthorized, code_of(type), std::move(text));
  }
  return std::nullopt;
}

void Session::refuse_later(std::uint32_t request_id, MessageType type, std::string text,
                           std::chrono::milliseconds delay) {
  refusal_pending_ = true;
  refusal_delay_.expires_after(delay);
  refusal_delay_.async_wait(
      asio::bind_executor(strand_, [self = shared_from_this(), request_id, type,
                                    text = std::move(text)](const asio::error_code& ec) mutable {
        self->contained("delayed refusal",
                        [&] {
                          self->refusal_pending_ = false;
                          if (ec || self->closed_ || self->failing_) return;
                          self->send_error(request_id, ErrorCode::unauthorized, code_of(type),
                                           std::move(text));
                          self->resume_reading_if_drained();
                        },
                        {request_id, code_of(type)});
      }));
}

void Session::handle_query(std::uint32_t request_id, const protocol::Query& query) {
  const std::shared_ptr<const motion::Clip>* clip =
      find_clip(request_id, MessageType::query, query.clip);
  if (!clip) return;
  if (auto error = check_mode(**clip, query.mode, query.kind, "QUERY")) {
    send_error(request_id, error->code, code_of(MessageType::query), std::move(error->text));
    return;
  }
  const std::size_t bones =
      query.bones.empty() ? (*clip)->skeleton.bone_count() : query.bones.size();
  if (query.times.size() * bones * (query.velocities ? 3 : 1) <= kInlineQueryBoneSamples) {
    if (closed_) return;
    std::optional<RequestError> error;
    try {
      // Straight into the pending output: no intermediate frame (on failure it is unchanged).
      error = answer_query(*clip, query, request_id, query_scratch_, pending_);
    } catch (const std::exception& e) {
      error = RequestError{ErrorCode::internal, fmt::format("QUERY: {}", e.what())};
    }
    if (error)
      send_error(request_id, error->code, code_of(MessageType::query), std::move(error->text));
    else if (!deferring_flush_)
      flush();
    return;
  }
  // Large batches run on the worker pool. Their answer's size is known before it is
  // evaluated, and it is counted against the reply bounds from now until it is written.
  protocol::PoseLayout layout;
  if (auto error =
          make_layout(**clip, query.kind, query.velocities, query.bones, "QUERY", layout)) {
    send_error(request_id, error->code, code_of(MessageType::query), std::move(error->text));
    return;
  }
  WaitingQuery job{request_id, query, *clip, poses_frame_bytes(layout, query.times.size())};
  if (reply_fits(job.reply_bytes)) {
    start_worker_query(std::move(job));
    return;
  }
  // Reading pauses (must_pause_input) until it fits.
  waiting_query_ = std::move(job);
  start_waiting_query();
}

std::size_t Session::reply_bytes_held() const noexcept {
  return query_reply_bytes_ + pending_.size() + writing_bytes_;
}

void Session::report_reply_bytes() noexcept {
  const std::size_t held = closed_ ? 0 : reply_bytes_held();
  context_.reply_bytes.add(static_cast<std::ptrdiff_t>(held) -
                           static_cast<std::ptrdiff_t>(reported_reply_bytes_));
  reported_reply_bytes_ = held;
}

bool Session::reply_fits(std::size_t bytes) const noexcept {
  const ServerConfig& config = context_.config;
  const std::size_t held = reply_bytes_held();
  // A session holding nothing may always take one answer, however large (at most one frame).
  const bool session_fits = held == 0 || held + bytes <= config.max_reply_bytes_per_session;
  return session_fits && context_.reply_bytes.held() + bytes <= config.max_reply_bytes_total;
}

bool Session::start_waiting_query() {
  if (!waiting_query_) return true;
  if (!reply_fits(waiting_query_->reply_bytes)) {
    // This session's own answers make room as they are written (on_written resumes); room in
    // the server's total comes from other sessions, so look again shortly.
    const std::size_t held = reply_bytes_held();
    if (held == 0 ||
        held + waiting_query_->reply_bytes <= context_.config.max_reply_bytes_per_session) {
      admission_retry_.expires_after(kAdmissionRetry);
      admission_retry_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
        if (!ec) self->contained("QUERY admission", [&] { self->resume_reading_if_drained(); });
      });
    }
    return false;
  }
  WaitingQuery job = std::move(*waiting_query_);
  waiting_query_.reset();
  start_worker_query(std::move(job));
  return true;
}

void Session::start_worker_query(WaitingQuery job) {
  ++queries_in_flight_;
  query_reply_bytes_ += job.reply_bytes;
  report_reply_bytes();
  asio::post(context_.workers, [self = shared_from_this(), job = std::move(job)]() mutable {
    // Nothing may escape into the pool's thread: it would end the process.
    try {
      std::vector<std::byte> frame;
      std::optional<RequestError> error;
      try {
        error = answer_query(std::move(job.clip), job.query, job.request_id, frame);
      } catch (const std::exception& e) {
        error = RequestError{ErrorCode::internal, std::string("QUERY: ") + e.what()};
      } catch (...) {
        error = RequestError{ErrorCode::internal, "QUERY: evaluation failed"};
      }
      if (error) frame = {};
      self->post_contained(
          "QUERY answer",
          [session = self.get(), request_id = job.request_id, bytes = job.reply_bytes,
           frame = std::move(frame), error = std::move(error)]() mutable {
            session->finish_worker_query(request_id, bytes, std::move(frame), std::move(error));
          },
          {job.request_id, code_of(MessageType::query)});
    } catch (...) {
      spdlog::error("session {}: QUERY {} lost in the worker pool", self->id_, job.request_id);
    }
  });
}

void Session::finish_worker_query(std::uint32_t request_id, std::size_t reply_bytes,
                                  std::vector<std::byte>&& frame,
                                  std::optional<RequestError> error) {
  --queries_in_flight_;
  query_reply_bytes_ -= reply_bytes;
  if (closed_ || failing_) {
    report_reply_bytes();
    return;
  }
  if (error)
    send_error(request_id, error->code, code_of(MessageType::query), std::move(error->text));
  else if (pending_.empty())
    send_frame_owned(std::move(frame));  // a big batch: no copy
  else
    send_frame(frame);
  report_reply_bytes();
  resume_reading_if_drained();
}

void Session::handle_subscribe(std::uint32_t request_id, const protocol::Subscribe& request) {
  const std::uint16_t type = code_of(MessageType::subscribe);
  const std::shared_ptr<const motion::Clip>* found =
      find_clip(request_id, MessageType::subscribe, request.clip);
  if (!found) return;
  std::shared_ptr<const motion::Clip> clip = *found;  // the stream keeps it past a reload
  if (auto error = check_mode(*clip, request.mode, request.kind, "SUBSCRIBE")) {
    send_error(request_id, error->code, type, std::move(error->text));
    return;
  }
  protocol::PoseLayout layout;
  if (auto error = make_layout(*clip, request.kind, request.velocities, request.bones, "SUBSCRIBE",
                               layout)) {
    send_error(request_id, error->code, type, std::move(error->text));
    return;
  }
  if (subscriptions_.size() >= kMaxSubscriptionsPerSession) {
    send_error(request_id, ErrorCode::resource_exhausted, type,
               fmt::format("SUBSCRIBE: at most {} subscriptions per connection",
                           kMaxSubscriptionsPerSession));
    return;
  }
  const std::uint32_t subscription_id = next_subscription_id_++;
  auto stream = std::make_unique<Subscription>(
      subscription_id, request_id, request, std::move(clip), std::move(layout), SteadyClock::now());
  const double rate = stream->rate_hz();
  send(request_id, protocol::Subscribed{subscription_id, rate});
  // SUBSCRIBED must leave before the first POSE, which the stream thread may send at once.
  flush();
  if (closed_ || failing_) return;
  spdlog::debug("session {}: subscription {} on \"{}\" at {} Hz", id_, subscription_id,
                request.clip, rate);
  auto entry = std::make_shared<StreamEntry>(std::move(stream), output_, weak_from_this());
  subscriptions_.emplace(subscription_id, entry);
  ++context_.stats.subscriptions_active;
  context_.streams.add(entry);  // the first frame is due now
}

void Session::handle_unsubscribe(std::uint32_t request_id, const protocol::Unsubscribe& request) {
  const auto it = subscriptions_.find(request.subscription_id);
  if (it == subscriptions_.end()) {
    send_error(request_id, ErrorCode::unknown_subscription, code_of(MessageType::unsubscribe),
               fmt::format("UNSUBSCRIBE.subscription_id: no subscription {} on this connection",
                           request.subscription_id));
    return;
  }
  end_subscription(it, request_id);
}

void Session::handle_stats(std::uint32_t request_id) {
  send(request_id, build_stats_reply({.counters = context_.stats,
                                      .started_at = context_.started_at,
                                      .reply_bytes_held = context_.reply_bytes.held(),
                                      .session_subscriptions = subscriptions_.size(),
                                      .clips = clip_set(),
                                      .rig = context_.rig}));
}

void Session::handle_reload(std::uint32_t request_id, const protocol::Reload& request) {
  std::optional<Principal> who =
      authorized(request_id, MessageType::reload, Role::operator_, request.token, "RELOAD");
  if (!who) return;
  context_.host.reload([self = shared_from_this(), request_id, who = std::move(*who)](
                           std::optional<std::string> error, std::size_t clip_count) {
    self->post_contained(
        "RELOAD answer",
        [session = self.get(), request_id, who, error = std::move(error), clip_count] {
          audit_log(session->peer_, who, "RELOAD",
                    error ? "error: " + *error : fmt::format("ok ({} clips)", clip_count));
          if (session->closed_ || session->failing_) return;
          // The error quotes clip files, whose bytes may be anything: send_error makes it
          // wire-safe.
          if (error)
            session->send_error(
                request_id, ErrorCode::invalid_argument, code_of(MessageType::reload),
                fmt::format("RELOAD: failed, still serving the previous {} clip(s): {}", clip_count,
                            *error));
          else
            session->send(request_id, protocol::Reloaded{static_cast<std::uint32_t>(clip_count)});
        },
        {request_id, code_of(MessageType::reload)});
  });
}

RigDriver* Session::attached_rig(std::uint32_t request_id, MessageType type,
                                 std::string_view capability) {
  if (context_.rig == nullptr)
    send_error(request_id, ErrorCode::unsupported, code_of(type),
               fmt::format("{}: no rig is attached to this server (capability {} absent)",
                           wire_name(type), capability));
  return context_.rig;
}

RigDriver::Done Session::rig_answer(std::uint32_t request_id, MessageType type,
                                    protocol::RigCommand answered, const char* entry, Principal who,
                                    std::string request) {
  return [self = shared_from_this(), request_id, type, answered, entry, who = std::move(who),
          request = std::move(request)](RigCommandResult result) {
    self->post_contained(
        entry,
        [session = self.get(), request_id, type, answered, who, request,
         result = std::move(result)]() mutable {
          audit_log(session->peer_, who, request,
                    result.error
                        ? "error: " + result.text
                        : fmt::format("ok (state {})", protocol::rig_state_name(result.state)));
          if (session->closed_ || session->failing_) return;
          if (result.error)
            session->send_error(request_id, *result.error, code_of(type), std::move(result.text));
          else
            session->send(request_id, protocol::RigStatus{answered, result.state});
        },
        {request_id, code_of(type)});
  };
}

void Session::handle_rig_control(std::uint32_t request_id, const protocol::RigControl& request) {
  RigDriver* rig = attached_rig(request_id, MessageType::rig_control, "rig-control");
  if (rig == nullptr) return;
  std::string action =
      request.command == protocol::RigCommand::seek
          ? fmt::format("RIG_CONTROL seek {}", request.seek_time)
          : fmt::format("RIG_CONTROL {}", protocol::rig_command_name(request.command));
  std::optional<Principal> who =
      authorized(request_id, MessageType::rig_control,
                 role_needed(MessageType::rig_control, request.command), request.token, action);
  if (!who) return;
  rig->command(request.command, request.seek_time, id_,
               rig_answer(request_id, MessageType::rig_control, request.command,
                          "RIG_CONTROL answer", std::move(*who), std::move(action)));
}

void Session::handle_rig_playback(std::uint32_t request_id, const protocol::RigPlayback& request) {
  RigDriver* rig = attached_rig(request_id, MessageType::rig_playback, "rig-playback");
  if (rig == nullptr) return;
  std::string action =
      fmt::format("RIG_PLAYBACK clip={} mode={} speed={} loop={}", quoted_name(request.clip),
                  protocol::query_mode_name(request.mode), request.speed, request.loop);
  std::optional<Principal> who =
      authorized(request_id, MessageType::rig_playback, Role::rig, request.token, action);
  if (!who) return;
  const RigPlaybackChoice choice{request.clip, std::string(protocol::query_mode_name(request.mode)),
                                 request.speed, request.loop};
  rig->select(choice, id_,
              rig_answer(request_id, MessageType::rig_playback, protocol::RigCommand::select,
                         "RIG_PLAYBACK answer", std::move(*who), std::move(action)));
}

// ---------------------------------------------------------------------------------- writing

void Session::send(std::uint32_t request_id, protocol::Body body) {
  if (closed_) return;
  try {
    // encode appends to the pending output and leaves it unchanged when it throws.
    protocol::encode(protocol::Message{request_id, std::move(body)}, pending_, version_);
  } catch (const std::exception& e) {
    // E.g. a STATS key over 65535 bytes: report rather than drop the request silently.
    send_error(request_id, ErrorCode::internal, 0,
               fmt::format("cannot encode reply: {}", e.what()));
    return;
  }
  if (!deferring_flush_) flush();
}

void Session::send_frame(std::span<const std::byte> frame) {
  if (closed_) return;
  pending_.insert(pending_.end(), frame.begin(), frame.end());
  if (!deferring_flush_) flush();
}

void Session::send_frame_owned(std::vector<std::byte>&& frame) {
  if (closed_) return;
  pending_ = std::move(frame);
  if (!deferring_flush_) flush();
}

void Session::send_error(std::uint32_t request_id, ErrorCode code, std::uint16_t failed_type,
                         std::string text) {
  ++context_.stats.errors;
  // Error texts quote outside input (a client's clip name, a clip file's bytes): made valid
  // UTF-8 within the str limit, so the ERROR always encodes.
  protocol::Error error{code, failed_type, protocol::wire_safe_text(text)};
  std::vector<std::byte> frame;
  protocol::encode(protocol::Message{request_id, std::move(error)}, frame);
  send_frame(frame);
}

void Session::fail(std::uint32_t request_id, ErrorCode code, std::uint16_t failed_type,
                   std::string text) {
  if (failing_ || closed_) return;
  drop_subscriptions();
  send_error(request_id, code, failed_type, std::move(text));
  failing_ = true;
  flush();
}

void Session::flush() {
  if (closed_) return;
  {
    std::unique_lock lock(output_->mutex);
    if (!output_->busy) flush_locked(lock);  // else on_written flushes again
  }
  report_reply_bytes();
}

void Session::flush_locked(std::unique_lock<std::mutex>& lock) {
  if (pending_.empty()) {
    lock.unlock();
    if (failing_) linger_then_close();
    return;
  }
  write_buffer_.clear();
  write_buffer_.swap(pending_);
  // Straight to the socket when it has room (the usual case for a small answer): no write
  // operation, completion handler or strand hop. Only what the kernel does not take goes
  // through async_write. Under the output lock, so no POSE frame lands inside the answer.
  std::size_t written = 0;
  const SendStatus status = output_->send_now(write_buffer_, written);
  if (status == SendStatus::failed) {
    const int error = errno;
    lock.unlock();
    spdlog::debug("session {}: write failed: {}", id_, std::strerror(error));
    do_close();
    return;
  }
  if (status == SendStatus::complete) {
    lock.unlock();
    if (write_buffer_.capacity() > kKeptWriteBufferBytes)
      write_buffer_ = {};
    else
      write_buffer_.clear();
    if (failing_) linger_then_close();
    // Reading may have paused on this output; resume outside the caller's parsing loop.
    if (read_paused_) post_contained("resume reading", [this] { resume_reading_if_drained(); });
    return;
  }
  output_->busy = true;
  lock.unlock();
  start_async_write(written);
}

void Session::start_async_write(std::size_t offset) {
  writing_bytes_ = write_buffer_.size() - offset;
  stream_.async_write(asio::buffer(write_buffer_.data() + offset, write_buffer_.size() - offset),
                      asio::bind_executor(strand_, [self = shared_from_this()](
                                                       const asio::error_code& ec, std::size_t) {
                        self->contained("write", [&] { self->on_written(ec); });
                      }));
}

void Session::write_handoff() {
  if (closed_) return;
  {
    const std::lock_guard lock(output_->mutex);
    if (!output_->busy || output_->handoff.empty()) return;
    // No Asio write is in flight (the stream thread only hands off while output is idle), so
    // write_buffer_ is free.
    write_buffer_.clear();
    write_buffer_.swap(output_->handoff);
  }
  start_async_write(0);
  report_reply_bytes();
}

void Session::on_written(const asio::error_code& ec) {
  std::unique_lock lock(output_->mutex);
  output_->busy = false;
  writing_bytes_ = 0;
  if (closed_) return;
  if (ec) {
    lock.unlock();
    spdlog::debug("session {}: write failed: {}", id_, ec.message());
    do_close();
    return;
  }
  // A big POSES answer must not pin its buffer for the session's lifetime (200 idle sessions
  // would each keep their largest answer so far).
  if (write_buffer_.capacity() > kKeptWriteBufferBytes) write_buffer_ = {};
  // Still under the lock: answers queued meanwhile (a SUBSCRIBED among them) leave before the
  // stream thread can send a POSE on the now idle output.
  flush_locked(lock);
  report_reply_bytes();
  resume_reading_if_drained();
}

// ---------------------------------------------------------------------------- subscriptions

void Session::drop_subscriptions() {
  for (auto& [id, entry] : subscriptions_) context_.streams.remove(*entry);
  context_.stats.subscriptions_active -= subscriptions_.size();
  subscriptions_.clear();
}

void Session::end_subscription(SubscriptionMap::iterator it, std::uint32_t request_id) {
  const std::shared_ptr<StreamEntry> entry = it->second;
  context_.streams.remove(*entry);  // from here on the stream is ours
  Subscription& stream = *entry->stream;
  std::vector<std::byte> remaining;
  try {
    while (stream.has_queued()) {
      const std::size_t before = remaining.size();
      try {
        stream.take_frame(remaining);
      } catch (...) {
        remaining.resize(before);
        throw;
      }
      ++context_.stats.frames_sent;
    }
  } catch (const std::exception& e) {
    // The frame that stopped the stream (stream_ended reports it); the rest is not sent.
    spdlog::debug("session {}: subscription {}: {}", id_, stream.id(), e.what());
  }
  if (!remaining.empty()) send_frame(remaining);
  const protocol::Unsubscribed done{stream.id(), stream.frames_sent(), stream.frames_dropped()};
  spdlog::debug("session {}: subscription {} ended ({} sent, {} dropped)", id_,
                done.subscription_id, done.frames_sent, done.frames_dropped);
  subscriptions_.erase(it);
  --context_.stats.subscriptions_active;
  send(request_id, done);
}

// ------------------------------------------------------------------------ timeouts and close

void Session::arm_deadline() {
  const auto& config = context_.config;
  // The handshake deadline counts from the connection, so chatter without HELLO cannot extend it.
  deadline_.expires_at(
      handshaken_ ? last_activity_ + std::chrono::milliseconds(config.idle_timeout_ms)
                  : connected_at_ + std::chrono::milliseconds(config.handshake_timeout_ms));
  deadline_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
    if (!ec) self->contained("timeout", [&] { self->on_deadline(); });
  });
}

void Session::on_deadline() {
  if (closed_ || failing_) return;
  const auto& config = context_.config;
  const auto now = std::chrono::steady_clock::now();
  if (!tls_established_) {
    if (now - connected_at_ >= std::chrono::milliseconds(config.handshake_timeout_ms)) {
      // No channel to send an ERROR on yet: the connection just ends.
      spdlog::warn("session {}: TLS handshake with {} not done within {} ms; closing", id_, peer_,
                   config.handshake_timeout_ms);
      ++context_.stats.tls_handshake_failures;
      do_close();
      return;
    }
  } else if (!handshaken_) {
    if (now - connected_at_ >= std::chrono::milliseconds(config.handshake_timeout_ms)) {
      spdlog::debug("session {}: no HELLO within {} ms", id_, config.handshake_timeout_ms);
      fail(0, ErrorCode::handshake_required, 0,
           fmt::format("no HELLO within {} ms; closing", config.handshake_timeout_ms));
      return;
    }
  } else if (subscriptions_.empty() && queries_in_flight_ == 0 &&
             now - last_activity_ >= std::chrono::milliseconds(config.idle_timeout_ms)) {
    // Idle counts from the last byte received, a partial frame's included (SPEC.md 2.2).
    spdlog::debug("session {}: idle for {} ms; closing", id_, config.idle_timeout_ms);
    do_close();
    return;
  } else if (!subscriptions_.empty() || queries_in_flight_ > 0) {
    last_activity_ = now;  // a streaming session is not idle
  }
  arm_deadline();
}

void Session::linger_then_close() {
  // Half-close so the peer reads the ERROR and sees EOF, then give it a moment before closing.
  stream_.shutdown_send(
      asio::bind_executor(strand_, [self = shared_from_this()](const asio::error_code&) {}));
  linger_.expires_after(kLingerAfterFatal);
  linger_.async_wait([self = shared_from_this()](const asio::error_code&) {
    self->contained("close", [&] { self->do_close(); });
  });
}

void Session::do_close() {
  if (closed_) return;
  closed_ = true;
  {
    // Before the socket closes: the stream thread must not send on a closed (reused) fd.
    const std::lock_guard lock(output_->mutex);
    output_->closed = true;
  }
  asio::error_code ignored;
  deadline_.cancel();
  linger_.cancel();
  admission_retry_.cancel();
  refusal_delay_.cancel();
  waiting_query_.reset();
  report_reply_bytes();  // gives back everything this session held
  drop_subscriptions();
  stream_.close();
  context_.host.session_closed(id_);
  spdlog::debug("session {}: closed", id_);
}

}  // namespace mocap::daemon
