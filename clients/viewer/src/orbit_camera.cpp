#include "orbit_camera.hpp"

#include <algorithm>
#include <cmath>

namespace mocap::viewer {

namespace {
constexpr double kRadiansPerPixel = 0.005;
}

OrbitCamera::OrbitCamera(glm::dvec3 target, double distance, double yaw_rad, double pitch_rad)
    : target_(target),
      distance_(std::clamp(distance, kMinDistance, kMaxDistance)),
      yaw_(yaw_rad),
      pitch_(std::clamp(pitch_rad, -kMaxPitchRad, kMaxPitchRad)) {}

void OrbitCamera::rotate(double dx_px, double dy_px) {
  yaw_ -= dx_px * kRadiansPerPixel;
  pitch_ = std::clamp(pitch_ + dy_px * kRadiansPerPixel, -kMaxPitchRad, kMaxPitchRad);
}

void OrbitCamera::pan(double dx_px, double dy_px, double viewport_height_px, const Lens& lens) {
  if (viewport_height_px <= 0.0) return;
  // World units per pixel at the target's depth, so the target follows the cursor.
  const double units_per_px =
      2.0 * distance_ * std::tan(lens.vertical_fov_rad * 0.5) / viewport_height_px;
  const CameraPose current = pose();
  const glm::dvec3 forward = glm::normalize(current.target - current.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, kWorldUp));
  const glm::dvec3 up = glm::cross(right, forward);
  target_ += (-dx_px * right + dy_px * up) * units_per_px;
}

void OrbitCamera::dolly(double factor) {
  if (!(factor > 0.0)) return;
  distance_ = std::clamp(distance_ * factor, kMinDistance, kMaxDistance);
}

CameraPose OrbitCamera::pose() const {
  const glm::dvec3 offset{std::cos(pitch_) * std::sin(yaw_), std::sin(pitch_),
                          std::cos(pitch_) * std::cos(yaw_)};
  return {target_ + offset * distance_, target_};
}

}  // namespace mocap::viewer
