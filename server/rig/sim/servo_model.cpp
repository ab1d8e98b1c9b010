#include "mocap/rig/sim/servo_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mocap::rig::sim {

ServoParams servo_params_for(const ActuatorConfig& actuator) {
  ServoParams params;
  params.time_constant_s = actuator.sim.time_constant_s;
  params.max_velocity =
      actuator.sim.max_velocity > 0.0 ? actuator.sim.max_velocity : 1.5 * actuator.max_velocity;
  params.max_acceleration = actuator.sim.max_acceleration > 0.0 ? actuator.sim.max_acceleration
                                                                : 1.5 * actuator.max_acceleration;
  params.backlash = actuator.sim.backlash;
  return params;
}

ServoModel::ServoModel(ServoParams params, double initial_position)
    : params_(params),
      target_(initial_position),
      motor_(initial_position),
      output_(initial_position) {
  if (!(params.max_velocity > 0.0) || !(params.max_acceleration > 0.0) ||
      params.time_constant_s < 0.0 || params.backlash < 0.0)
    throw std::invalid_argument("servo model needs positive limits and non-negative lag/backlash");
}

void ServoModel::set_enabled(bool enabled) {
  enabled_ = enabled;
  if (!enabled) velocity_ = 0.0;
}

void ServoModel::step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  // Fixed 1 ms sub-steps keep the lag stable whatever the caller's period.
  constexpr double kMaxStep = 1e-3;
  while (dt > 0.0) {
    const double h = std::min(dt, kMaxStep);
    integrate(h);
    dt -= h;
  }
}

void ServoModel::integrate(double h) {
  if (enabled_) {
    const double error = target_ - motor_;
    const double tau = std::max(params_.time_constant_s, h);
    const double desired = std::clamp(error / tau, -params_.max_velocity, params_.max_velocity);
    const double dv = std::clamp(desired - velocity_, -params_.max_acceleration * h,
                                 params_.max_acceleration * h);
    velocity_ += dv;
    motor_ += velocity_ * h;
  }
  // Backlash: the output only follows once the motor has crossed the dead zone.
  const double half = params_.backlash / 2.0;
  if (motor_ - output_ > half) output_ = motor_ - half;
  if (motor_ - output_ < -half) output_ = motor_ + half;
}

}  // namespace mocap::rig::sim
