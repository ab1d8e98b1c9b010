#include "device_drive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/backends.hpp"
#include "mocap/rig/cyclic_timer.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "rig_tool_common.hpp"
#include "sine_trajectory.hpp"

namespace mocap::rig::tools {

namespace {

TransportKind rig_transport_kind(const RigConfig& config) {
  std::set<TransportKind> kinds;
  for (const ActuatorConfig& actuator : config.actuators)
    kinds.insert(config.transport_of(actuator).kind);
  if (kinds.size() != 1) return TransportKind::sim;
  return *kinds.begin();
}

}  // namespace

bool is_device_rig(const RigConfig& config) {
  const TransportKind kind = rig_transport_kind(config);
  return !config.actuators.empty() && (kind == TransportKind::hid || kind == TransportKind::usb);
}

int run_device_drive(const DriveOptions& options) {
  const RigConfig config = load_drive_rig(options, "");
  const std::size_t count = config.actuators.size();
  const double period_s = 1.0 / config.update_rate_hz;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  const SineTrajectory sine(config, options.amplitude, options.frequency_hz);

  std::FILE* log = options.log_file.empty() ? nullptr : std::fopen(options.log_file.c_str(), "w");
  if (!options.log_file.empty() && log == nullptr)
    throw std::runtime_error("cannot write the log file " + options.log_file);
  auto log_line = [&](const char* format, auto... values) {
    if (log != nullptr) std::fprintf(log, format, values...);
  };
  // Events the VM scenario waits for go out at once; tick lines are flushed with them.
  auto log_event = [&](const char* format, auto... values) {
    if (log == nullptr) return;
    std::fprintf(log, format, values...);
    std::fflush(log);
  };
  log_line("rig %s %zu %.17g\n", config.name.c_str(), count, config.update_rate_hz);
  for (std::size_t i = 0; i < count; ++i)
    log_line("sine %zu %.17g %.17g %.17g\n", i, sine.axes()[i].center, sine.axes()[i].amplitude,
             options.frequency_hz);

  BackendOptions backend_options;
  backend_options.hid_path = options.hid_path;
  // The backend kinds are named as the transport kinds they drive.
  const std::unique_ptr<ActuatorBackend> device =
      make_backend(to_string(rig_transport_kind(config)), config, backend_options);
  ActuatorBackend& backend = *device;
  backend.open();
  auto report_faults = [&](double t) {
    for (const BackendFault& fault : backend.poll_faults()) {
      std::fprintf(stderr, "mocap-rig-drive: fault: %s\n", fault.message.c_str());
      log_event("fault %.6f %s\n", t, fault.message.c_str());
    }
  };

  SafetyEnvelope envelope(config);
  // Arms from the device-reported positions: waits up to --settle for every actuator's, a
  // board that never reports starts from home.
  auto arm = [&](double t) {
    std::vector<ActuatorFeedback> feedback;
    const std::int64_t settle_end =
        monotonic_ns() + static_cast<std::int64_t>(options.settle_s * 1e9);
    while (true) {
      feedback = backend.read_feedback();
      if (std::all_of(feedback.begin(), feedback.end(),
                      [](const ActuatorFeedback& item) { return item.position.has_value(); }) ||
          monotonic_ns() >= settle_end || !backend.connected())
        break;
      backend.between_ticks(0.010, std::chrono::milliseconds(10));
    }
    const std::vector<std::optional<double>> reported = reported_positions(feedback, count);
    if (!envelope.arm(reported)) return false;
    backend.arm();
    log_line("armed %.6f", t);
    for (const std::optional<double>& position : reported) {
      if (position)
        log_line(" %.17g", *position);
      else
        log_line(" home");
    }
    log_event("\n");
    return true;
  };
  if (!arm(0.0)) {
    report_faults(0.0);
    throw std::runtime_error("the safety envelope refused to arm (a device is outside its limits)");
  }

  const auto ticks = static_cast<std::int64_t>(std::llround(options.duration_s / period_s));
  bool estop_sent = false, link_up = true;
  std::int64_t losses = 0;
  SineDriveStep step(sine, envelope, period_s, options.stop_poses_at_s);
  CyclicTimer timer(period_ns, 1);
  timer.start();
  for (std::int64_t tick = 0; tick < ticks && !stop_requested; ++tick) {
    const double t = static_cast<double>(tick) * period_s;
    if (options.estop_at_s >= 0.0 && t >= options.estop_at_s && !estop_sent) {
      envelope.estop();
      estop_sent = true;
      log_event("estop-requested %.6f\n", t);
    }
    if (link_up && !backend.connected()) {
      link_up = false;
      ++losses;
      envelope.disarm();
      log_event("lost %.6f\n", t);
    } else if (!link_up && backend.connected()) {
      link_up = true;
      log_event("reconnected %.6f\n", t);
      if (!estop_sent &&
          !(step.poses_stopped() && envelope.state() == EnvelopeState::watchdog_disabled))
        if (!arm(t)) log_event("rearm-refused %.6f\n", t);
    }
    step.run(t, backend, log_line, log_event);
    backend.read_feedback();
    report_faults(t);
    backend.between_ticks(period_s, std::chrono::milliseconds(0));
    timer.wait();
  }
  if (!estop_sent && envelope.state() != EnvelopeState::watchdog_disabled) {
    envelope.disarm();
    apply(envelope.tick(period_s), backend);
    log_event("disarmed\n");
  }
  report_faults(options.duration_s);
  const std::string statistics = backend.statistics_text();
  backend.close();
  if (log != nullptr) std::fclose(log);
  std::printf(
      "mocap-rig-drive: rig '%s', %zu actuators at %.0f Hz for %.2f s: %lld ticks, %lld missed "
      "periods, %lld device losses; %s; final state %s\n",
      config.name.c_str(), count, config.update_rate_hz, options.duration_s,
      static_cast<long long>(ticks), static_cast<long long>(timer.counters().missed_periods),
      static_cast<long long>(losses), statistics.c_str(), to_string(envelope.state()));
  return 0;
}

}  // namespace mocap::rig::tools
