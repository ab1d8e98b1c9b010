#pragma once
// Orbit (turntable-style trackball) camera: yaw about world up and clamped pitch around a
// target. Mouse: left drag rotates, right/middle drag pans, wheel dollies.

#include "camera_view.hpp"

namespace mocap::viewer {

class OrbitCamera {
 public:
  OrbitCamera(glm::dvec3 target, double distance, double yaw_rad, double pitch_rad);

  // Drag deltas in pixels of a viewport `viewport_height` pixels tall.
  void rotate(double dx_px, double dy_px);
  void pan(double dx_px, double dy_px, double viewport_height_px, const Lens& lens);
  // factor > 1 moves away, < 1 moves closer; the distance stays within [min, max].
  void dolly(double factor);
  void set_target(glm::dvec3 target) { target_ = target; }

  CameraPose pose() const;
  double distance() const { return distance_; }
  double pitch() const { return pitch_; }
  double yaw() const { return yaw_; }

  static constexpr double kMaxPitchRad = 1.5;  // stays off the poles so lookAt is defined
  static constexpr double kMinDistance = 0.5;
  static constexpr double kMaxDistance = 5000.0;

 private:
  glm::dvec3 target_;
  double distance_;
  double yaw_;
  double pitch_;
};

}  // namespace mocap::viewer
