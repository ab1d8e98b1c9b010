#pragma once
// What mocap-rig-drive's two loops (CAN in rig_drive_main.cpp, HID/USB in device_drive.cpp)
// share: their options, and the per-period step of sine pose, envelope tick, setpoints to the
// backend and the log lines the rig tests read.

#include <algorithm>
#include <cmath>
#include <string>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "rig_tool_common.hpp"
#include "sine_trajectory.hpp"

namespace mocap::rig::tools {

struct DriveOptions {
  std::string rig_file, log_file;
  std::string interface;  // CAN rigs: instead of the rig file's
  std::string hid_path;   // HID rigs: this hidraw node instead of the VID/PID/serial lookup
  double duration_s = 2.0;
  double rate_hz = 0.0;  // 0: the rig file's update rate
  double amplitude = 0.6;
  double frequency_hz = 1.0;
  double estop_at_s = -1.0;
  double stop_poses_at_s = -1.0;
  double settle_s = 0.5;
};

// The rig file (CAN rigs on `interface` when it is not empty) at the options' rate; a --rate
// override keeps the watchdog timeout in seconds.
inline RigConfig load_drive_rig(const DriveOptions& options, const std::string& interface) {
  RigConfig config = load_rig_for_interface(options.rig_file, interface);
  if (options.rate_hz > 0.0) {
    const double timeout_s = config.watchdog_timeout_s();
    config.update_rate_hz = options.rate_hz;
    config.watchdog_periods =
        std::max(1, static_cast<int>(std::lround(timeout_s * options.rate_hz)));
  }
  return config;
}

class SineDriveStep {
 public:
  SineDriveStep(const SineTrajectory& sine, SafetyEnvelope& envelope, double period_s,
                double stop_poses_at_s)
      : sine_(sine),
        envelope_(envelope),
        period_s_(period_s),
        stop_poses_at_s_(stop_poses_at_s),
        last_state_(envelope.state()) {}

  bool poses_stopped() const noexcept { return poses_stopped_; }

  // One period at time t. `log` writes tick lines, `event` the lines a scenario waits for
  // (both printf-like). The sine starts once soft start has brought the rig to its first pose
  // (the centre), so tracking begins at rest instead of chasing a sine that ran on meanwhile.
  template <typename Log, typename Event>
  void run(double t, ActuatorBackend& backend, Log&& log, Event&& event) {
    if (stop_poses_at_s_ >= 0.0 && t >= stop_poses_at_s_) {
      if (!poses_stopped_) event("poses-stopped %.6f\n", t);
      poses_stopped_ = true;
    } else {
      envelope_.submit_pose(sine_.source_values(sine_started_ ? t - sine_start_s_ : 0.0));
    }
    const EnvelopeOutput out = envelope_.tick(period_s_);
    apply(out, backend);
    log("tick %.6f %s", t, to_string(out.command));
    for (const ActuatorSetpoint& setpoint : out.setpoints)
      log(" %.17g %.17g", setpoint.position, setpoint.velocity);
    log("\n");
    if (envelope_.state() != last_state_) {
      last_state_ = envelope_.state();
      event("state %.6f %s\n", t, to_string(last_state_));
      if (last_state_ == EnvelopeState::tracking && !sine_started_) {
        sine_started_ = true;
        sine_start_s_ = t + period_s_;
        event("sine-start %.17g\n", sine_start_s_);
      }
    }
  }

 private:
  const SineTrajectory& sine_;
  SafetyEnvelope& envelope_;
  double period_s_;
  double stop_poses_at_s_;
  EnvelopeState last_state_;
  bool poses_stopped_ = false;
  // A plain pair, not std::optional: g++ 12 -O2 warns maybe-uninitialized on the optional.
  bool sine_started_ = false;
  double sine_start_s_ = 0.0;
};

}  // namespace mocap::rig::tools
