#include "service_notifier.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <asio/post.hpp>

#if MOCAP_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace mocap::daemon {
namespace {

std::string counted(std::uint64_t count, const char* noun) {
  return fmt::format("{} {}{}", count, noun, count == 1 ? "" : "s");
}

// STATUS= is one line of `systemctl status`, and a newline would end the assignment: the first
// line only, cut to a readable length.
std::string one_short_line(const std::string& text) {
  constexpr std::size_t kLongest = 160;
  std::string line = text.substr(0, text.find('\n'));
  if (line.size() > kLongest) line = line.substr(0, kLongest - 3) + "...";
  return line;
}

std::uint64_t monotonic_microseconds() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000u +
         static_cast<std::uint64_t>(now.tv_nsec) / 1'000u;
}

}  // namespace

std::string service_status_text(const ServiceStatus& status,
                                const std::optional<std::string>& reload_error) {
  std::string text =
      fmt::format("serving {} to {}, {}", counted(status.clips, "clip"),
                  counted(status.clients, "client"), counted(status.streams, "stream"));
  if (reload_error) text += "; last reload failed: " + one_short_line(*reload_error);
  return text;
}

ServiceNotifier::ServiceNotifier(asio::io_context& io, bool enabled) : io_(io), timer_(io) {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  if (!enabled || socket == nullptr || *socket == '\0') return;
#if MOCAP_HAVE_SYSTEMD
  active_ = true;
  std::uint64_t timeout_us = 0;
  // Checks WATCHDOG_PID too: pings are for the process the manager watches, not a child.
  const int watchdog = sd_watchdog_enabled(0, &timeout_us);
  if (watchdog < 0) {
    spdlog::warn("WATCHDOG_USEC / WATCHDOG_PID cannot be read ({}): no watchdog pings",
                 std::strerror(-watchdog));
  } else if (watchdog > 0 && timeout_us > 0) {
    // Half the timeout, as sd_watchdog_enabled(3) advises: a late tick still arrives in time.
    watchdog_ping_ = std::chrono::microseconds(std::max<std::uint64_t>(timeout_us / 2, 1));
    tick_period_ = std::min<std::chrono::microseconds>(kStatusPeriod, watchdog_ping_);
  }
#else
  spdlog::warn(
      "NOTIFY_SOCKET is set, but this mocapd was built without libsystemd (MOCAP_SYSTEMD=OFF): it "
      "cannot tell the service manager it is ready; run it as Type=simple");
#endif
}

void ServiceNotifier::ready(StatusSource status) {
  if (!active_ || stopped_) return;
  status_source_ = std::move(status);
  last_status_ = current_status();
  send("READY=1\nSTATUS=" + last_status_);
  if (watchdog_ping_.count() > 0)
    spdlog::info("service manager notified: ready; watchdog ping every {} ms",
                 std::chrono::duration_cast<std::chrono::milliseconds>(watchdog_ping_).count());
  else
    spdlog::info("service manager notified: ready");
  schedule_tick();
}

void ServiceNotifier::reloading() {
  if (!active_ || stopped_) return;
  if (reloads_in_flight_++ > 0) return;  // the manager already knows a reload is under way
  last_status_ = "reloading clips";
  send(fmt::format("RELOADING=1\nMONOTONIC_USEC={}\nSTATUS={}", monotonic_microseconds(),
                   last_status_));
}

void ServiceNotifier::reloaded(std::optional<std::string> error) {
  if (!active_) return;  // fixed at construction: safe to read from a worker
  asio::post(io_, [this, error = std::move(error)]() mutable {
    if (stopped_) return;
    reload_error_ = std::move(error);
    if (reloads_in_flight_ > 0 && --reloads_in_flight_ > 0) return;
    last_status_ = current_status();
    send("READY=1\nSTATUS=" + last_status_);
  });
}

void ServiceNotifier::stopping() {
  if (stopped_) return;
  stopped_ = true;
  timer_.cancel();
  if (active_) send("STOPPING=1\nSTATUS=shutting down");
}

void ServiceNotifier::schedule_tick() {
  timer_.expires_after(tick_period_);
  timer_.async_wait([this](const asio::error_code& ec) {
    if (ec || stopped_) return;
    tick();
    schedule_tick();
  });
}

void ServiceNotifier::tick() {
  // Runs on the I/O thread, which turns every socket, timer and signal of the daemon: a loop
  // that stops turning stops the pings, and the manager restarts the service.
  std::string state;
  if (watchdog_ping_.count() > 0) state = "WATCHDOG=1";
  if (reloads_in_flight_ == 0) {
    std::string status = current_status();
    if (status != last_status_) {
      last_status_ = std::move(status);
      state += (state.empty() ? "STATUS=" : "\nSTATUS=") + last_status_;
    }
  }
  if (!state.empty()) send(state);
}

std::string ServiceNotifier::current_status() {
  return service_status_text(status_source_ ? status_source_() : ServiceStatus{}, reload_error_);
}

void ServiceNotifier::send(const std::string& state) {
#if MOCAP_HAVE_SYSTEMD
  const int result = sd_notify(0, state.c_str());
  if (result < 0 && !warned_send_failure_) {
    warned_send_failure_ = true;
    const char* socket = std::getenv("NOTIFY_SOCKET");
    spdlog::warn("cannot notify the service manager at NOTIFY_SOCKET={}: {}",
                 socket != nullptr ? socket : "", std::strerror(-result));
  }
#else
  (void)state;
  (void)warned_send_failure_;
#endif
}

}  // namespace mocap::daemon
