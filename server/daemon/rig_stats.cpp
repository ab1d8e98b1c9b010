#include "rig_stats.hpp"

#include <string>

#include <fmt/format.h>

namespace mocap::daemon {
namespace {

// Fractional values travel as decimal text: STATS values are u64 or str.
std::string number(double value) { return fmt::format("{:.6g}", value); }

}  // namespace

void append_rig_stats(const RigStatusSnapshot& status, std::vector<protocol::StatEntry>& entries) {
  const auto text = [&](std::string key, std::string value) {
    entries.push_back({"rig." + std::move(key), std::move(value)});
  };
  const auto count = [&](std::string key, std::uint64_t value) {
    entries.push_back({"rig." + std::move(key), value});
  };
  text("name", status.rig_name);
  text("backend", status.backend);
  text("rate_hz", number(status.rate_hz));
  text("state", std::string(protocol::rig_state_name(status.state)));
  text("envelope_state", status.envelope_state);
  count("armed",
        status.state == protocol::RigState::armed || status.state == protocol::RigState::running
            ? 1
            : 0);
  count("faults", status.faults);
  count("backend_faults", status.backend_faults);
  text("last_fault", status.last_fault);
  count("connected", status.connected ? 1 : 0);
  count("device_losses", status.device_losses);
  count("reconnects", status.reconnects);
  count("playing", status.playing ? 1 : 0);
  text("clip", status.clip);
  text("mode", status.mode);
  text("speed", number(status.speed));
  count("loop", status.loop ? 1 : 0);
  text("playback_time_s", fmt::format("{:.6f}", status.playback_time));
  count("ticks", status.ticks);
  count("missed_periods", status.missed_periods);
  text("period_jitter_p50_us", fmt::format("{:.1f}", status.jitter_p50_us));
  text("period_jitter_p99_us", fmt::format("{:.1f}", status.jitter_p99_us));
  text("period_jitter_max_us", fmt::format("{:.1f}", status.jitter_max_us));
  count("controller", status.controller);
  text("on_client_lost", status.on_client_lost);
  count("clients_lost", status.clients_lost);
  text("last_client_lost", status.last_client_lost);
  text("command_log", status.command_log.state);
  count("command_log_errors", status.command_log.errors);
  count("command_log_bytes", status.command_log.bytes);
  count("command_log_lines_dropped", status.command_log.lines_dropped);
  text("command_log_error", status.command_log.last_error);
  count("actuator_count", status.actuators.size());
  for (const RigActuatorStatus& actuator : status.actuators) {
    const std::string prefix = "actuator." + actuator.name + ".";
    text(prefix + "commanded", number(actuator.commanded));
    text(prefix + "target", number(actuator.target));
    text(prefix + "actual", actuator.actual ? number(*actuator.actual) : "unknown");
    text(prefix + "error", actuator.error ? number(*actuator.error) : "unknown");
  }
}

}  // namespace mocap::daemon
