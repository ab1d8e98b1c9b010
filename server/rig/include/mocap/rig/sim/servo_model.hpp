#pragma once
// An in-process servo: first-order lag towards its target with velocity and acceleration
// limits, and backlash between the motor and the output it reports.

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::sim {

struct ServoParams {
  double time_constant_s = 0.02;
  double max_velocity = 1.0;
  double max_acceleration = 1.0;
  double backlash = 0.0;  // full width of the dead zone
};

// Resolves the rig file's sim section (0 means "1.5 × the actuator's own limit").
ServoParams servo_params_for(const ActuatorConfig& actuator);

class ServoModel {
 public:
  ServoModel(ServoParams params, double initial_position);

  void set_target(double target) { target_ = target; }
  // A disabled servo stops driving: the motor comes to rest where it is.
  void set_enabled(bool enabled);
  void step(double dt);

  double target() const { return target_; }
  bool enabled() const { return enabled_; }
  double motor_position() const { return motor_; }
  double output_position() const { return output_; }
  double velocity() const { return velocity_; }
  double tracking_error() const { return target_ - output_; }

 private:
  void integrate(double dt);

  ServoParams params_;
  double target_;
  double motor_;
  double output_;
  double velocity_ = 0.0;
  bool enabled_ = false;
};

}  // namespace mocap::rig::sim
