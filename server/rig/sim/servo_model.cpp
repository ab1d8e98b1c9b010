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
  // Sub-steps of at most 1 ms keep the lag stable whatever the caller's period. Their number is
  // bounded, so a huge dt (a host that stalled for minutes, or 1e300 s, which `dt -= 1 ms` would
  // never bring down) costs a bounded time: beyond kMaxSubsteps ms the sub-steps lengthen, which
  // stays stable because the lag is never shorter than a sub-step and the limits clamp.
  constexpr double kMaxStep = 1e-3;
  constexpr int kMaxSubsteps = 1000;
  const double longest = std::max(kMaxStep, dt / kMaxSubsteps);
  for (int i = 0; i <= kMaxSubsteps && dt > 0.0; ++i) {
    const double h = std::min(dt, longest);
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
