// mocap-rig-drive: drives a rig file's CAN actuators from a synthetic sine trajectory through
// the SafetyEnvelope and the SocketCAN backend, at the rig's update rate. Test program for
// the backend on vcan/real buses (the daemon does this from motion data later). Can trigger
// an e-stop or stop the poses (watchdog) at a given time, logs every tick's command, and
// measures period jitter and missed periods. Rigs on hid or usb transports run through
// device_drive.hpp instead (same options, plus unplug/replug handling).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <thread>

#include "device_drive.hpp"
#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/cyclic_timer.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "mocap/rig/socketcan/socketcan_backend.hpp"
#include "rig_tool_common.hpp"
#include "sine_trajectory.hpp"

namespace {

using namespace mocap::rig;

using tools::DriveOptions;

int run(const DriveOptions& options) {
  const RigConfig config = tools::load_drive_rig(options, options.interface);
  const std::size_t count = config.actuators.size();
  const double period_s = 1.0 / config.update_rate_hz;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  const tools::SineTrajectory sine(config, options.amplitude, options.frequency_hz);

  std::FILE* log = options.log_file.empty() ? nullptr : std::fopen(options.log_file.c_str(), "w");
  if (!options.log_file.empty() && log == nullptr)
    throw std::runtime_error("cannot write the log file " + options.log_file);
  auto log_line = [&](const char* format, auto... values) {
    if (log != nullptr) std::fprintf(log, format, values...);
  };
  log_line("rig %s %zu %.17g\n", config.name.c_str(), count, config.update_rate_hz);
  for (std::size_t i = 0; i < count; ++i)
    log_line("sine %zu %.17g %.17g %.17g\n", i, sine.axes()[i].center, sine.axes()[i].amplitude,
             options.frequency_hz);

  socketcan::SocketCanBackend backend(config);
  backend.open();
  std::set<std::string> reported;
  auto report_faults = [&] {
    for (const BackendFault& fault : backend.poll_faults())
      if (reported.insert(fault.message).second)
        std::fprintf(stderr, "mocap-rig-drive: fault: %s\n", fault.message.c_str());
  };

  // Start from where the devices say they are (ODrive answers requests, MIT only commands).
  std::vector<ActuatorFeedback> feedback;
  const std::int64_t settle_end =
      monotonic_ns() + static_cast<std::int64_t>(options.settle_s * 1e9);
  while (monotonic_ns() < settle_end) {
    feedback = backend.read_feedback();
    if (std::all_of(feedback.begin(), feedback.end(),
                    [](const ActuatorFeedback& item) { return item.position.has_value(); }))
      break;
    backend.service(std::chrono::milliseconds(10));
  }
  SafetyEnvelope envelope(config);
  if (!envelope.arm(reported_positions(feedback, count))) {
    report_faults();
    throw std::runtime_error("the safety envelope refused to arm (a device is outside its limits)");
  }
  backend.arm();
  log_line("armed\n");

  const auto ticks = static_cast<std::int64_t>(std::llround(options.duration_s / period_s));
  CyclicTimer timer(period_ns, static_cast<std::size_t>(std::max<std::int64_t>(ticks, 1)));
  bool estop_sent = false;
  tools::SineDriveStep step(sine, envelope, period_s, options.stop_poses_at_s);
  timer.start();
  for (std::int64_t tick = 0; tick < ticks && !tools::stop_requested; ++tick) {
    const double t = static_cast<double>(tick) * period_s;
    if (options.estop_at_s >= 0.0 && t >= options.estop_at_s && !estop_sent) {
      envelope.estop();
      estop_sent = true;
      log_line("estop-requested %.6f\n", t);
    }
    step.run(t, backend, log_line, log_line);
    backend.read_feedback();
    report_faults();

    backend.service(std::chrono::milliseconds(0));
    timer.wait();  // a missed period resynchronises; no catch-up burst
  }
  if (!estop_sent && envelope.state() != EnvelopeState::watchdog_disabled) {
    envelope.disarm();
    apply(envelope.tick(period_s), backend);
    log_line("disarmed\n");
  }
  backend.service(std::chrono::milliseconds(20));
  report_faults();
  // Every actuator answered at some point, and each answer carries the kernel's receive time
  // (SO_TIMESTAMPNS, CLOCK_REALTIME): a stamp far from now means the option did not work.
  const auto realtime_now = std::chrono::system_clock::now().time_since_epoch();
  std::size_t stamped = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const auto age = realtime_now - backend.last_feedback_time(i);
    if (backend.last_feedback_time(i).count() > 0 && age >= std::chrono::seconds(-1) &&
        age < std::chrono::minutes(5))
      ++stamped;
  }
  const socketcan::BackendStatistics stats = backend.statistics();
  const CycleStatistics timing = timer.statistics();
  backend.close();
  if (log != nullptr) std::fclose(log);
  std::printf(
      "mocap-rig-drive: rig '%s', %zu actuators at %.0f Hz for %.2f s: %lld ticks, %lld missed "
      "periods, period jitter p50 %.1f us, p99 %.1f us, max %.1f us; frames sent %llu, received "
      "%llu, tx-queue-full %llu, superseded %llu, error frames %llu; final state %s\n",
      config.name.c_str(), count, config.update_rate_hz, options.duration_s,
      static_cast<long long>(ticks), static_cast<long long>(timing.missed_periods),
      timing.jitter_p50_us, timing.jitter_p99_us, timing.jitter_max_us,
      static_cast<unsigned long long>(stats.frames_sent),
      static_cast<unsigned long long>(stats.frames_received),
      static_cast<unsigned long long>(stats.tx_queue_full),
      static_cast<unsigned long long>(stats.setpoints_superseded),
      static_cast<unsigned long long>(stats.error_frames), to_string(envelope.state()));
  std::printf("mocap-rig-drive: kernel-timestamped feedback from %zu of %zu actuators\n", stamped,
              count);
  return stamped == count ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Drives a rig file's CAN, HID or Maestro actuators along a sine through the safety "
      "envelope"};
  DriveOptions options;
  app.add_option("--rig", options.rig_file, "Rig file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--interface", options.interface,
                 "CAN interface to use instead of the rig file's");
  app.add_option("--duration", options.duration_s, "Seconds of ticks")->check(CLI::PositiveNumber);
  app.add_option("--rate", options.rate_hz, "Tick rate in Hz (default: the rig file's)");
  app.add_option("--amplitude", options.amplitude, "Sine amplitude, fraction of half range")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--frequency", options.frequency_hz, "Sine frequency in Hz")
      ->check(CLI::PositiveNumber);
  app.add_option("--estop-at", options.estop_at_s, "E-stop at this time (s)");
  app.add_option("--stop-poses-at", options.stop_poses_at_s,
                 "Stop submitting poses at this time (s): the watchdog must stop the rig");
  app.add_option("--settle", options.settle_s,
                 "Seconds to wait for device positions before arming");
  app.add_option("--log", options.log_file, "Write every tick's command to this file");
  app.add_option("--hid-path", options.hid_path,
                 "HID rigs: open this hidraw node instead of looking up VID/PID/serial");
  CLI11_PARSE(app, argc, argv);
  tools::install_stop_signals();
  try {
    if (tools::is_device_rig(tools::load_rig_for_interface(options.rig_file, ""))) {
      return tools::run_device_drive(options);
    }
    return run(options);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mocap-rig-drive: %s\n", error.what());
    return 1;
  }
}
