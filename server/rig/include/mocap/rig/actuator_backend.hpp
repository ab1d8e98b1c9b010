#pragma once
// The interface every rig backend (socketcan, hid, usb, sim) implements. Backends only move
// bytes: every setpoint they receive has already passed the SafetyEnvelope. Which backends are
// built in, and building one by kind: mocap/rig/backends.hpp.

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/safety_envelope.hpp"

namespace mocap::rig {

struct ActuatorFeedback {
  std::size_t actuator = 0;        // index into RigConfig::actuators
  std::optional<double> position;  // actuator units; nullopt when the device cannot report
  std::optional<double> velocity;  // actuator units/s
  bool enabled = false;            // the device reports it is driving the output
  std::uint32_t device_error = 0;  // device-specific error bits (0: none)
};

struct BackendFault {
  static constexpr std::size_t kWholeRig = std::numeric_limits<std::size_t>::max();
  std::size_t actuator = kWholeRig;
  std::string message;
};

// A device or interface a backend cannot reach: open() found nothing, or could not open it.
// The message names the device (or CAN interface) and why.
class BackendError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ActuatorBackend {
 public:
  ActuatorBackend() = default;
  virtual ~ActuatorBackend() = default;
  // A backend owns devices, sockets and handles: it is never copied.
  ActuatorBackend(const ActuatorBackend&) = delete;
  ActuatorBackend& operator=(const ActuatorBackend&) = delete;

  // Opens every device; throws BackendError naming the first that cannot be found or opened.
  virtual void open() = 0;
  virtual void close() = 0;
  // Enables the drives (closed loop / motor mode / operation enabled).
  virtual void arm() = 0;
  virtual void disarm() = 0;
  // One setpoint per actuator, in RigConfig order.
  virtual void send_setpoints(std::span<const ActuatorSetpoint> setpoints) = 0;
  // The devices' own stop command.
  virtual void estop() = 0;
  virtual std::vector<ActuatorFeedback> read_feedback() = 0;

  // Faults observed since the last call (device errors, lost devices, decode failures).
  std::vector<BackendFault> poll_faults();

  // Lets the backend's world move on between ticks, `dt` seconds of rig time after the last
  // call: simulated devices advance by `dt`; a backend with its own I/O waits up to `wait` for
  // it and does what is due (ServicedBackend::service). By default nothing is due.
  virtual void between_ticks(double /*dt*/, std::chrono::milliseconds /*wait*/) {}
  // Every device is open (false while one is lost). A bus or a simulation has none to lose.
  virtual bool connected() const { return true; }
  // Successful re-opens of a lost device since open(); a bus never re-opens: 0.
  virtual std::uint64_t reconnects() const { return 0; }
  // The backend's own counters as one line of text ("frames sent 10, ..."); "" without any.
  virtual std::string statistics_text() const { return {}; }

 protected:
  void report_fault(BackendFault fault);
  // One fault per actuator whose feedback carries device error bits, naming it and the bits.
  void report_device_errors(const RigConfig& config, std::span<const ActuatorFeedback> feedback);

 private:
  std::vector<BackendFault> faults_;
};

// Carries out one envelope tick on a backend: motion -> send_setpoints, disable -> disarm,
// estop -> estop, none -> nothing.
void apply(const EnvelopeOutput& output, ActuatorBackend& backend);

// Device-reported positions ordered by actuator, for SafetyEnvelope::arm().
std::vector<std::optional<double>> reported_positions(std::span<const ActuatorFeedback> feedback,
                                                      std::size_t actuator_count);

}  // namespace mocap::rig
