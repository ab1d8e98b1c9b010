#include "mocap/rig/trajectory_limiter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mocap::rig {

namespace {

// Largest speed v >= 0 with v·dt + v²/(2a) <= distance: moving at v for this step still leaves
// room to brake to rest within `distance`.
double speed_that_can_stop_within(double distance, double accel, double dt) {
  if (distance <= 0.0) return 0.0;
  const double a_dt = accel * dt;
  return -a_dt + std::sqrt(a_dt * a_dt + 2.0 * accel * distance);
}

}  // namespace

TrajectoryLimiter::TrajectoryLimiter(AxisLimits limits) : limits_(limits) {
  if (!(limits.min_position < limits.max_position) || !(limits.max_velocity > 0.0) ||
      !(limits.max_acceleration > 0.0))
    throw std::invalid_argument("trajectory limiter needs min < max and positive v/a limits");
  reset(limits.min_position);
}

void TrajectoryLimiter::reset(double position) {
  state_.position = std::clamp(position, limits_.min_position, limits_.max_position);
  state_.velocity = 0.0;
}

double TrajectoryLimiter::stopping_position() const {
  const double v = state_.velocity;
  return state_.position + v * std::abs(v) / (2.0 * limits_.max_acceleration);
}

AxisState TrajectoryLimiter::step(double target, double dt, double speed_scale) {
  if (!(dt > 0.0) || !std::isfinite(dt)) return state_;
  speed_scale = std::clamp(speed_scale, 1e-6, 1.0);
  const double v_max = limits_.max_velocity * speed_scale;
  // Braking always uses the full deceleration so that the invariant (stop before the limits)
  // holds whatever speed_scale says; only speeding up is scaled.
  const double a_max = limits_.max_acceleration;
  const double a_up = a_max * speed_scale;
  if (!std::isfinite(target)) target = state_.position;
  target = std::clamp(target, limits_.min_position, limits_.max_position);

  const double p = state_.position;
  const double v = state_.velocity;
  const double error = target - p;
  const double toward = error >= 0.0 ? 1.0 : -1.0;
  double desired = toward * std::min(v_max, speed_that_can_stop_within(std::abs(error), a_max, dt));

  // Acceleration bound: speeding up (|v| growing in v's direction) is limited to a_up·dt,
  // slowing down or reversing to a_max·dt.
  const double low = v - a_max * dt;
  const double high = v + a_max * dt;
  double next = std::clamp(desired, low, high);
  if (std::abs(next) > std::abs(v) && next * v >= 0.0) {
    const double grow = a_up * dt;
    next = std::clamp(next, v - grow, v + grow);
  }
  next = std::clamp(next, -limits_.max_velocity, limits_.max_velocity);

  // Never move so that braking could no longer stop inside the limits. Braking at a_max from
  // a state that met the invariant always satisfies this, so it only trims rounding.
  const double up_room = speed_that_can_stop_within(limits_.max_position - p, a_max, dt);
  const double down_room = speed_that_can_stop_within(p - limits_.min_position, a_max, dt);
  next = std::clamp(next, std::min(-down_room, high), std::max(up_room, low));

  double position = p + next * dt;
  position = std::clamp(position, limits_.min_position, limits_.max_position);
  state_.velocity = (position - p) / dt;
  state_.position = position;
  return state_;
}

}  // namespace mocap::rig
