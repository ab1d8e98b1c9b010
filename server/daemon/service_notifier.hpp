#pragma once
// Tells the service manager that started mocapd (systemd, Type=notify: sd_notify(3)) how the
// daemon is doing: READY=1 once the clips are loaded and every listener is open; STATUS= text
// (clips served, clients, streams), refreshed when it changes; RELOADING=1 with MONOTONIC_USEC
// and then READY=1 around every reload (SIGHUP or RELOAD); STOPPING=1 when shutdown begins; and
// WATCHDOG=1 from the I/O thread when the manager asks for pings (WatchdogSec=, WATCHDOG_USEC).
// A process that was not started by a service manager (no NOTIFY_SOCKET) sends nothing.
//
// Threading: every call but reloaded() is made on the I/O thread; reloaded() may come from a
// worker and is posted there. The timer runs on the I/O thread and is cancelled by stopping(),
// so it never keeps io.run() from returning.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <asio/io_context.hpp>
#include <asio/steady_timer.hpp>

namespace mocap::daemon {

// What STATUS= reports.
struct ServiceStatus {
  std::size_t clips = 0;
  std::uint64_t clients = 0;
  std::uint64_t streams = 0;
};

// "serving 2 clips to 1 client, 3 streams", plus "; last reload failed: WHY" while the most
// recent reload failed. Long reasons are cut (STATUS= is one line of `systemctl status`).
std::string service_status_text(const ServiceStatus& status,
                                const std::optional<std::string>& reload_error);

class ServiceNotifier {
 public:
  using StatusSource = std::function<ServiceStatus()>;

  // How often STATUS= is compared with what was last sent (and sent when it differs).
  static constexpr std::chrono::milliseconds kStatusPeriod{1000};

  // `enabled` false: never notifies (the daemon sets it; in-process test servers must not talk
  // to a manager the test runner happens to run under).
  ServiceNotifier(asio::io_context& io, bool enabled);
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;

  // True when notifications go to a service manager.
  bool active() const noexcept { return active_; }
  // The ping interval (half of WATCHDOG_USEC), or zero when the watchdog is off.
  std::chrono::microseconds watchdog_ping_interval() const noexcept { return watchdog_ping_; }

  // READY=1 with the first STATUS=; starts the status refresh and watchdog timer.
  void ready(StatusSource status);
  // RELOADING=1 with MONOTONIC_USEC (what systemd >= 253 expects of a reload).
  void reloading();
  // READY=1 with a fresh STATUS= after a reload; `error` when it failed (the old clips stay).
  void reloaded(std::optional<std::string> error);
  // STOPPING=1; stops the timer. Later calls send nothing.
  void stopping();

 private:
  void schedule_tick();
  void tick();
  std::string current_status();
  void send(const std::string& state);

  asio::io_context& io_;
  asio::steady_timer timer_;
  bool active_ = false;
  bool stopped_ = false;
  bool warned_send_failure_ = false;
  std::chrono::microseconds watchdog_ping_{0};
  std::chrono::microseconds tick_period_{kStatusPeriod};
  int reloads_in_flight_ = 0;  // READY=1 waits for the last of overlapping reloads
  StatusSource status_source_;
  std::string last_status_;
  std::optional<std::string> reload_error_;
};

}  // namespace mocap::daemon
