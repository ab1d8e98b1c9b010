#pragma once
// What a session needs from the server, and nothing more: the config, the clip store, the
// counters, the stream engine, the worker pool, the rig, the server-wide reply bound and the
// two things a session asks the server to do (reload, forget a closed session). The server
// fills one SessionContext and implements SessionHost; sessions see only this header, so the
// dependency runs one way: server -> session -> session_context.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <asio/thread_pool.hpp>

#include "access_control.hpp"
#include "clip_store.hpp"
#include "config.hpp"
#include "rig_driver.hpp"
#include "server_stats.hpp"
#include "stream_engine.hpp"

namespace mocap::daemon {

// Reply bytes all sessions hold (docs/server.md "Memory bounds"); each session reports the
// change of its own share.
class ReplyBytesTotal {
 public:
  void add(std::ptrdiff_t delta) noexcept {
    held_.fetch_add(static_cast<std::size_t>(delta), std::memory_order_relaxed);
  }
  std::size_t held() const noexcept { return held_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::size_t> held_{0};
};

// `done(error, clip_count)` runs on a worker thread (error empty on success; on failure the old
// clips stay).
using ReloadDone = std::function<void(std::optional<std::string> error, std::size_t clips)>;

// The server's side of the requests a session cannot serve alone.
class SessionHost {
 public:
  // Rebuilds the clips on a worker and swaps them in.
  virtual void reload(ReloadDone done) = 0;
  // Called on the session's strand (the I/O thread) once the session has closed.
  virtual void session_closed(std::uint64_t id) = 0;

 protected:
  ~SessionHost() = default;
};

// Everything here outlives every session (the server owns it).
struct SessionContext {
  const ServerConfig& config;
  ClipStore& clips;
  ServerStats& stats;
  StreamEngine& streams;
  asio::thread_pool& workers;
  RigDriver* rig;  // nullptr when no rig is configured
  std::chrono::steady_clock::time_point started_at;
  ReplyBytesTotal& reply_bytes;
  SessionHost& host;
  AccessControl& access;  // roles, tokens and their backoff
};

}  // namespace mocap::daemon
