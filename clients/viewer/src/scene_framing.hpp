#pragma once
// Camera placement that depends on the character: sizes from its height, and the tracking
// camera's state at a clip time, replayed from a short history so screenshots are
// reproducible (the same time always gives the same picture).

#include <string>

#include "orbit_camera.hpp"
#include "pose_source.hpp"
#include "scene_renderer.hpp"
#include "tracking_camera.hpp"

namespace mocap::viewer {

TrackingSettings tracking_settings_for(const SceneScale& scale, const PoseFrame& pose);
OrbitCamera orbit_camera_for(const SceneScale& scale, const PoseFrame& pose);

// Seconds of root history replayed at 60 Hz before `time` (the springs forget their start).
inline constexpr double kTrackingWarmupS = 2.0;

// A tracking camera in the state it reaches at `time` when run at 60 Hz from
// time - kTrackingWarmupS (clamped at 0 outside loop mode), using one root-only QUERY.
// `shift` moves the followed point off the root (--compare side by side: halfway across).
TrackingCamera warmed_tracking_camera(PoseSource& source, const std::string& clip, SampleMode mode,
                                      double time, const TrackingSettings& settings,
                                      const glm::dvec3& shift = glm::dvec3(0.0));

}  // namespace mocap::viewer
