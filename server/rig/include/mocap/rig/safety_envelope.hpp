#pragma once
// The safety envelope every backend sits behind: per tick, the latest pose -> commanded
// setpoints that stay inside each actuator's limits. See docs/rig-safety.md for the exact order
// of operations.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/trajectory_limiter.hpp"

namespace mocap::rig {

enum class EnvelopeState {
  disarmed,           // no motion commands at all
  soft_start,         // ramping (reduced speed) from the start position to the first pose
  tracking,           // following poses
  watchdog_stopping,  // poses stopped arriving: decelerating to hold/home
  watchdog_disabled,  // stopped and disabled after a watchdog trip; needs arm() again
  estopped,           // latched; needs reset_estop() and arm()
};
const char* to_string(EnvelopeState state);

// Fault bits (EnvelopeOutput::raised and SafetyEnvelope::latched_faults()).
namespace fault {
constexpr std::uint32_t non_finite_input = 1u << 0;     // NaN/inf pose value: target held
constexpr std::uint32_t watchdog = 1u << 1;             // poses stopped arriving
constexpr std::uint32_t estop = 1u << 2;                // e-stop requested
constexpr std::uint32_t start_out_of_limits = 1u << 3;  // arm refused: device outside limits
constexpr std::uint32_t pose_size_mismatch = 1u << 4;   // pose ignored: wrong value count
}  // namespace fault

// What the backend must do this tick.
enum class CommandKind {
  none,     // send nothing
  motion,   // send `setpoints`
  disable,  // switch the drives off (sent once on disarm / after a watchdog stop)
  estop,    // the device's own stop command (repeated every tick while latched)
};
const char* to_string(CommandKind kind);

struct ActuatorSetpoint {
  double position = 0.0;  // actuator units, always within [min_position, max_position]
  double velocity = 0.0;  // actuator units/s, the limiter's velocity (feed-forward)
};

struct EnvelopeOutput {
  CommandKind command = CommandKind::none;
  std::vector<ActuatorSetpoint> setpoints;  // one per actuator when command == motion
  std::uint32_t raised = 0;                 // fault bits raised during this tick
};

class SafetyEnvelope {
 public:
  explicit SafetyEnvelope(const RigConfig& config);

  // Starts motion from the device-reported positions (an empty span or a nullopt entry means
  // unknown: start from home). Refused (false, fault::start_out_of_limits) when a reported
  // position lies outside its limits, and while e-stopped.
  bool arm(std::span<const std::optional<double>> reported_positions = {});
  void disarm();
  void estop();
  // Clears a latched e-stop; the envelope is then disarmed and must be armed again.
  void reset_estop();

  // The latest pose: one source value per actuator (ChannelMapping::combine output). Applied
  // on the next tick; also feeds the watchdog.
  void submit_pose(std::span<const double> source_values);

  EnvelopeOutput tick(double dt);

  EnvelopeState state() const { return state_; }
  bool armed() const;
  std::uint32_t latched_faults() const { return latched_; }
  void clear_faults() { latched_ = 0; }
  std::size_t actuator_count() const { return axes_.size(); }
  // Last commanded state and current target of an actuator (actuator units).
  const AxisState& commanded(std::size_t actuator) const;
  double target(std::size_t actuator) const;

 private:
  struct Axis {
    double scale, offset, sign, deadband, home;
    TrajectoryLimiter limiter;
    double target;
  };

  void raise(std::uint32_t bits, EnvelopeOutput& out);
  void apply_pending_pose(EnvelopeOutput& out);
  bool all_at_target(bool within_deadband) const;
  EnvelopeOutput motion_step(double dt, double speed_scale, EnvelopeOutput out);

  std::vector<Axis> axes_;
  double watchdog_timeout_s_;
  WatchdogAction watchdog_action_;
  double soft_start_scale_;

  EnvelopeState state_ = EnvelopeState::disarmed;
  bool disable_pending_ = false;
  std::vector<double> pending_pose_;
  bool pose_pending_ = false;
  bool fresh_pose_ = false;  // a pose arrived since the last tick (watchdog)
  bool first_pose_taken_ = false;
  double since_pose_s_ = 0.0;
  std::uint32_t latched_ = 0;
  std::uint32_t pending_raise_ = 0;
};

}  // namespace mocap::rig
