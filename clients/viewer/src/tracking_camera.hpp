#pragma once
// Tracking camera: follows the root's horizontal position and heading through critically
// damped springs and looks at it with world up, so it never rolls (docs/viewer.md).

#include <glm/gtc/quaternion.hpp>

#include "camera_view.hpp"
#include "damped_spring.hpp"

namespace mocap::viewer {

struct TrackingSettings {
  double distance = 3.0;                           // horizontal eye-to-target distance, world units
  double eye_height = 0.5;                         // eye height above the target
  double target_height = 1.0;                      // world height of the point looked at
  double azimuth_offset_rad = 1.5707963267948966;  // 90 deg: side view of the heading
  double position_half_life_s = 0.08;
  double heading_half_life_s = 0.4;  // slower: filters the root's per-stride yaw sway
};

// Yaw about world up of a rotation's forward (+Z) axis: atan2(f.x, f.z) of R * (0, 0, 1).
// Returns `fallback` when forward is (nearly) vertical, which has no heading.
double heading_of(const glm::dquat& rotation, double fallback);

class TrackingCamera {
 public:
  explicit TrackingCamera(TrackingSettings settings = {});

  // Jumps straight to the root (first frame, or after a seek) with zero velocity.
  void snap(const glm::dvec3& root_position, double root_heading_rad);
  // One frame: springs advance `dt_s` towards the root. Snaps when never snapped before.
  void update(const glm::dvec3& root_position, double root_heading_rad, double dt_s);

  CameraPose pose() const;
  const TrackingSettings& settings() const { return settings_; }
  void set_settings(const TrackingSettings& settings) { settings_ = settings; }
  bool initialised() const { return initialised_; }
  // Smoothed state, for tests and the panel.
  glm::dvec2 smoothed_ground_position() const { return {x_.value, z_.value}; }
  double smoothed_heading() const { return heading_.value; }

 private:
  TrackingSettings settings_;
  bool initialised_ = false;
  SpringState x_;
  SpringState z_;
  SpringState heading_;  // unwrapped: may leave (-pi, pi] so it never spins the long way
};

}  // namespace mocap::viewer
