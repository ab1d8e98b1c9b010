#pragma once
// The daemon: listeners, sessions, the QUERY worker pool, the clip store, reload and signals.
//
// Threading: one thread runs the io_context (all socket I/O, timers and session state, each
// session on its own strand); the stream thread (StreamEngine) samples and sends every
// subscription's POSE frames; QUERY batches and reloads run on the asio::thread_pool and post
// their results back. Clips are immutable and shared, so workers read them without locks.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <asio/io_context.hpp>
#include <asio/signal_set.hpp>
#include <asio/ssl/context.hpp>
#include <asio/thread_pool.hpp>

#include "clip_store.hpp"
#include "config.hpp"
#include "listener.hpp"
#include "rig_driver.hpp"
#include "server_name.hpp"
#include "server_stats.hpp"
#include "service_notifier.hpp"
#include "session_context.hpp"
#include "stream_engine.hpp"

namespace mocap::daemon {

class Session;
class OscPublishers;
class DdsPublishers;

// Where the clip list comes from, so that a reload can rebuild it: the config file (re-read on
// every reload) plus the --clip flags layered on top.
struct ClipListSource {
  std::optional<std::filesystem::path> config_file;
  std::vector<ClipSpec> flag_clips;

  std::vector<ClipSpec> resolve() const;  // throws ConfigError, also when it finds no clip
};

struct ServerOptions {
  ServerConfig config;
  ClipListSource clip_source;
  std::optional<std::filesystem::path> port_file;
  // Tell a service manager (systemd Type=notify) about readiness, reloads, stopping and the
  // watchdog when NOTIFY_SOCKET asks for it (service_notifier.hpp). The daemon sets it.
  bool notify_service_manager = false;
};

// Owns the sessions it accepts and hands each one only its SessionContext
// (session_context.hpp): sessions never see this class.
class Server final : private SessionHost {
 public:
  // Loads the clips (throws on failure: the daemon does not start with a broken library).
  Server(asio::io_context& io, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds every listener (throws naming the endpoint), writes the port file, starts accepting
  // and handling signals. Returns the bound endpoints.
  std::vector<std::string> start();
  // Stops accepting, closes every session, stops signal handling; io.run() then returns.
  void shutdown();
  // Joins the stream thread and the worker pool after io.run() returned.
  void join_workers();

  // Rebuilds the clips on a worker and swaps them in; `done(error, clip_count)` runs on a
  // worker thread (error empty on success; on failure the old clips stay).
  using ReloadDone = daemon::ReloadDone;
  void reload(ReloadDone done) override;

  const ServerConfig& config() const noexcept { return options_.config; }
  ClipStore& clips() noexcept { return clips_; }
  ServerStats& stats() noexcept { return stats_; }
  asio::thread_pool& workers() noexcept { return workers_; }
  StreamEngine& streams() noexcept { return streams_; }
  // The rig being driven, or nullptr when none is configured.
  RigDriver* rig() noexcept { return rig_.get(); }
  std::chrono::steady_clock::time_point started_at() const noexcept { return started_at_; }

  // Reply bytes all sessions hold (docs/server.md "Memory bounds").
  std::size_t reply_bytes_held() const noexcept { return reply_bytes_.held(); }

 private:
  void session_closed(std::uint64_t id) override;
  void on_accept(StreamSocket socket, bool is_tcp, bool tls);
  // Refuses (ConfigError) a listener other machines can reach with neither TLS nor a token,
  // unless server.allow_insecure_remote; warns when that lets it through.
  void check_exposure(const Listener& listener, const EndpointSpec& spec) const;
  // SIGHUP: a new TLS context from the [server.tls] files for the connections accepted from now
  // on; on failure the current one stays, and why is logged.
  void reload_tls_certificate();
  // Whether a new connection from `peer` must be refused, and why (empty: accept it).
  std::string refusal_reason(const std::string& peer) const;
  void wait_for_signal();
  void write_port_file(const std::vector<std::string>& endpoints) const;
  void stop_outputs();  // joins the OSC and DDS output threads; idempotent

  asio::io_context& io_;
  ServerOptions options_;
  ClipStore clips_;
  ServerStats stats_;
  StreamEngine streams_;
  asio::thread_pool workers_;
  asio::signal_set signals_;
  ServiceNotifier notifier_;
  std::unique_ptr<RigDriver> rig_;
  // [[osc]] outputs (osc_publisher.hpp); null without any, and in a build without OSC. A
  // shared_ptr, whose deleter is bound where it is made: the type stays incomplete here.
  std::shared_ptr<OscPublishers> osc_;
  std::shared_ptr<DdsPublishers> dds_;  // [[dds]] publications (dds_publisher.hpp), the same way
  ReplyBytesTotal reply_bytes_;
  AccessControl access_;  // credentials of the config (and --auth-token)
  std::chrono::steady_clock::time_point started_at_;
  SessionContext session_context_;  // after everything it refers to
  int estop_signal_ = 0;            // SIGUSR1/SIGUSR2 when it e-stops the rig
  std::vector<std::unique_ptr<Listener>> listeners_;
  // What new tls:// connections get (io thread only); each session keeps the one it began with.
  std::shared_ptr<asio::ssl::context> tls_context_;
  struct SessionSlot {
    std::weak_ptr<Session> session;
    std::string peer;  // peer_of()
  };
  std::map<std::uint64_t, SessionSlot> sessions_;              // io thread only
  std::map<std::string, std::uint32_t> connections_per_peer_;  // io thread only
  std::uint64_t next_session_id_ = 1;
  bool stopping_ = false;
};

}  // namespace mocap::daemon
