#include "mocap/rig/safety_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace mocap::rig {

const char* to_string(EnvelopeState state) {
  switch (state) {
    case EnvelopeState::disarmed:
      return "disarmed";
    case EnvelopeState::soft_start:
      return "soft_start";
    case EnvelopeState::tracking:
      return "tracking";
    case EnvelopeState::watchdog_stopping:
      return "watchdog_stopping";
    case EnvelopeState::watchdog_disabled:
      return "watchdog_disabled";
    case EnvelopeState::estopped:
      return "estopped";
  }
  return "?";
}

const char* to_string(CommandKind kind) {
  switch (kind) {
    case CommandKind::none:
      return "none";
    case CommandKind::motion:
      return "motion";
    case CommandKind::disable:
      return "disable";
    case CommandKind::estop:
      return "estop";
  }
  return "?";
}

SafetyEnvelope::SafetyEnvelope(const RigConfig& config)
    : watchdog_timeout_s_(config.watchdog_timeout_s()),
      watchdog_action_(config.watchdog_action),
      soft_start_scale_(config.soft_start_speed_scale) {
  if (config.actuators.empty()) throw std::invalid_argument("safety envelope: rig has no actuator");
  if (!(watchdog_timeout_s_ > 0.0) || !std::isfinite(watchdog_timeout_s_))
    throw std::invalid_argument("safety envelope: watchdog timeout must be positive");
  for (const ActuatorConfig& actuator : config.actuators) {
    AxisLimits limits{actuator.min_position, actuator.max_position, actuator.max_velocity,
                      actuator.max_acceleration};
    Axis axis{actuator.scale,        actuator.offset,        actuator.invert ? -1.0 : 1.0,
              actuator.deadband,     actuator.home_position, TrajectoryLimiter(limits),
              actuator.home_position};
    axis.limiter.reset(actuator.home_position);
    axes_.push_back(axis);
  }
  pending_pose_.assign(axes_.size(), 0.0);
}

bool SafetyEnvelope::armed() const {
  return state_ == EnvelopeState::soft_start || state_ == EnvelopeState::tracking ||
         state_ == EnvelopeState::watchdog_stopping;
}

const AxisState& SafetyEnvelope::commanded(std::size_t actuator) const {
  return axes_.at(actuator).limiter.state();
}

double SafetyEnvelope::target(std::size_t actuator) const { return axes_.at(actuator).target; }

void SafetyEnvelope::raise(std::uint32_t bits, EnvelopeOutput& out) {
  out.raised |= bits;
  latched_ |= bits;
}

bool SafetyEnvelope::arm(std::span<const std::optional<double>> reported_positions) {
  if (state_ == EnvelopeState::estopped) return false;
  if (armed()) return true;
  std::vector<double> start(axes_.size());
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const Axis& axis = axes_[i];
    const AxisLimits& limits = axis.limiter.limits();
    start[i] = axis.home;
    if (i < reported_positions.size() && reported_positions[i]) {
      const double reported = *reported_positions[i];
      // Starting outside the limits would mean commanding a position outside them.
      const double tolerance = 1e-9 * (limits.max_position - limits.min_position);
      if (!std::isfinite(reported) || reported < limits.min_position - tolerance ||
          reported > limits.max_position + tolerance) {
        pending_raise_ |= fault::start_out_of_limits;
        latched_ |= fault::start_out_of_limits;
        return false;
      }
      start[i] = reported;
    }
  }
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    axes_[i].limiter.reset(start[i]);
    axes_[i].target = axes_[i].limiter.state().position;
  }
  state_ = EnvelopeState::soft_start;
  disable_pending_ = false;
  first_pose_taken_ = false;
  pose_pending_ = false;  // only poses that arrive after arming count
  fresh_pose_ = false;
  since_pose_s_ = 0.0;
  return true;
}

void SafetyEnvelope::disarm() {
  if (state_ == EnvelopeState::estopped) return;
  if (state_ != EnvelopeState::disarmed) disable_pending_ = true;
  state_ = EnvelopeState::disarmed;
}

void SafetyEnvelope::estop() {
  if (state_ != EnvelopeState::estopped) {
    pending_raise_ |= fault::estop;
    latched_ |= fault::estop;
  }
  state_ = EnvelopeState::estopped;
  disable_pending_ = false;
}

void SafetyEnvelope::reset_estop() {
  if (state_ == EnvelopeState::estopped) state_ = EnvelopeState::disarmed;
}

void SafetyEnvelope::submit_pose(std::span<const double> source_values) {
  if (source_values.size() != axes_.size()) {
    pending_raise_ |= fault::pose_size_mismatch;
    latched_ |= fault::pose_size_mismatch;
    return;
  }
  std::copy(source_values.begin(), source_values.end(), pending_pose_.begin());
  pose_pending_ = true;
  fresh_pose_ = true;
}

void SafetyEnvelope::apply_pending_pose(EnvelopeOutput& out) {
  if (!pose_pending_) return;
  pose_pending_ = false;
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    Axis& axis = axes_[i];
    const double raw = pending_pose_[i];
    // 1. reject non-finite input; 2. map; 3. deadband; 4. clamp.
    const double mapped = axis.offset + axis.sign * axis.scale * raw;
    if (!std::isfinite(raw) || !std::isfinite(mapped)) {
      raise(fault::non_finite_input, out);
      continue;  // hold the last safe target
    }
    if (std::abs(mapped - axis.target) <= axis.deadband) continue;
    const AxisLimits& limits = axis.limiter.limits();
    axis.target = std::clamp(mapped, limits.min_position, limits.max_position);
  }
}

bool SafetyEnvelope::all_at_target(bool within_deadband) const {
  for (const Axis& axis : axes_) {
    const AxisLimits& limits = axis.limiter.limits();
    const double exact = 1e-6 * (limits.max_position - limits.min_position);
    const double tolerance = within_deadband ? std::max(axis.deadband, exact) : exact;
    const AxisState& state = axis.limiter.state();
    if (std::abs(state.position - axis.target) > tolerance) return false;
    if (std::abs(axis.limiter.stopping_position() - state.position) > tolerance) return false;
  }
  return true;
}

EnvelopeOutput SafetyEnvelope::motion_step(double dt, double speed_scale, EnvelopeOutput out) {
  out.command = CommandKind::motion;
  out.setpoints.resize(axes_.size());
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const AxisState state = axes_[i].limiter.step(axes_[i].target, dt, speed_scale);
    out.setpoints[i] = {state.position, state.velocity};
  }
  return out;
}

EnvelopeOutput SafetyEnvelope::tick(double dt) {
  EnvelopeOutput out;
  out.raised = pending_raise_;
  pending_raise_ = 0;
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.0;
  const bool fresh_pose = std::exchange(fresh_pose_, false);

  switch (state_) {
    case EnvelopeState::estopped:
      out.command = CommandKind::estop;
      return out;
    case EnvelopeState::disarmed:
    case EnvelopeState::watchdog_disabled:
      pose_pending_ = false;
      if (disable_pending_) out.command = CommandKind::disable;
      disable_pending_ = false;
      return out;
    default:
      break;
  }

  // The watchdog measures how long poses have not arrived, not how late this tick is: a pose
  // submitted since the last tick is fresh however long that tick took.
  since_pose_s_ = fresh_pose ? 0.0 : since_pose_s_ + dt;
  if (state_ != EnvelopeState::watchdog_stopping &&
      since_pose_s_ >= watchdog_timeout_s_ * (1.0 - 1e-9)) {
    raise(fault::watchdog, out);
    state_ = EnvelopeState::watchdog_stopping;
    for (Axis& axis : axes_) {
      const AxisLimits& limits = axis.limiter.limits();
      axis.target = watchdog_action_ == WatchdogAction::home
                        ? axis.home
                        : std::clamp(axis.limiter.stopping_position(), limits.min_position,
                                     limits.max_position);
    }
  }

  if (dt == 0.0) {  // nothing to integrate; repeat the last setpoints
    out.command = CommandKind::motion;
    for (const Axis& axis : axes_)
      out.setpoints.push_back({axis.limiter.state().position, axis.limiter.state().velocity});
    return out;
  }

  switch (state_) {
    case EnvelopeState::soft_start: {
      // Ramp, at reduced speed, to the first pose that arrives; later poses wait.
      if (!first_pose_taken_ && pose_pending_) {
        apply_pending_pose(out);
        first_pose_taken_ = true;
      }
      out = motion_step(dt, soft_start_scale_, std::move(out));
      if (first_pose_taken_ && all_at_target(true)) state_ = EnvelopeState::tracking;
      return out;
    }
    case EnvelopeState::tracking:
      apply_pending_pose(out);
      return motion_step(dt, 1.0, std::move(out));
    case EnvelopeState::watchdog_stopping:
      pose_pending_ = false;
      out = motion_step(dt, 1.0, std::move(out));
      // Disable only once really at rest, so the drive does not drop a moving load.
      if (all_at_target(false)) {
        state_ = EnvelopeState::watchdog_disabled;
        disable_pending_ = true;
      }
      return out;
    default:
      return out;
  }
}

}  // namespace mocap::rig
