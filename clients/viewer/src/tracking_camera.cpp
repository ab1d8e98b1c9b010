#include "tracking_camera.hpp"

#include <cmath>

namespace mocap::viewer {

double heading_of(const glm::dquat& rotation, double fallback) {
  const glm::dvec3 forward = rotation * glm::dvec3(0.0, 0.0, 1.0);
  const double horizontal = std::hypot(forward.x, forward.z);
  if (horizontal < 1e-6) return fallback;
  return std::atan2(forward.x, forward.z);
}

TrackingCamera::TrackingCamera(TrackingSettings settings) : settings_(settings) {}

void TrackingCamera::snap(const glm::dvec3& root_position, double root_heading_rad) {
  x_ = {root_position.x, 0.0};
  z_ = {root_position.z, 0.0};
  heading_ = {root_heading_rad, 0.0};
  initialised_ = true;
}

void TrackingCamera::update(const glm::dvec3& root_position, double root_heading_rad, double dt_s) {
  if (!initialised_) {
    snap(root_position, root_heading_rad);
    return;
  }
  const double position_omega = spring_frequency_for_half_life(settings_.position_half_life_s);
  const double heading_omega = spring_frequency_for_half_life(settings_.heading_half_life_s);
  x_ = step_critically_damped(x_, root_position.x, position_omega, dt_s);
  z_ = step_critically_damped(z_, root_position.z, position_omega, dt_s);
  // Aim at the copy of the target heading nearest the current one (no 2*pi spins).
  const double heading_target = heading_.value + wrap_angle(root_heading_rad - heading_.value);
  heading_ = step_critically_damped(heading_, heading_target, heading_omega, dt_s);
}

CameraPose TrackingCamera::pose() const {
  const glm::dvec3 target{x_.value, settings_.target_height, z_.value};
  const double azimuth = heading_.value + settings_.azimuth_offset_rad;
  const glm::dvec3 horizontal_offset{std::sin(azimuth), 0.0, std::cos(azimuth)};
  const glm::dvec3 eye =
      target + horizontal_offset * settings_.distance + kWorldUp * settings_.eye_height;
  return {eye, target};
}

}  // namespace mocap::viewer
