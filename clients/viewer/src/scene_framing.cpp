#include "scene_framing.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace mocap::viewer {

namespace {
double character_height(const SceneScale& scale) { return 2.0 * scale.grid_spacing; }
}  // namespace

TrackingSettings tracking_settings_for(const SceneScale& scale, const PoseFrame& pose) {
  const double height = character_height(scale);
  TrackingSettings settings;
  settings.distance = 2.6 * height;
  settings.eye_height = 0.3 * height;
  settings.target_height = pose.origins.empty() ? scale.ground_height + 0.5 * height
                                                : std::max(pose.origins[0].y - 0.05 * height,
                                                           scale.ground_height + 0.3 * height);
  return settings;
}

OrbitCamera orbit_camera_for(const SceneScale& scale, const PoseFrame& pose) {
  const double height = character_height(scale);
  glm::dvec3 target{0.0, scale.ground_height + 0.5 * height, 0.0};
  double yaw = 0.0;
  if (!pose.origins.empty()) {
    target.x = pose.origins[0].x;
    target.z = pose.origins[0].z;
    yaw = heading_of(pose.rotations[0], 0.0) + std::numbers::pi / 2.0;
  }
  return OrbitCamera(target, 3.0 * height, yaw, 0.2);
}

TrackingCamera warmed_tracking_camera(PoseSource& source, const std::string& clip, SampleMode mode,
                                      double time, const TrackingSettings& settings,
                                      const glm::dvec3& shift) {
  constexpr double kStep = 1.0 / 60.0;
  const double start =
      mode == SampleMode::loop ? time - kTrackingWarmupS : std::max(0.0, time - kTrackingWarmupS);
  const int steps = static_cast<int>(std::floor((time - start) / kStep + 1e-9));
  std::vector<double> times;
  // Walk backwards from `time` so the last sample is exactly the requested time.
  for (int i = steps; i >= 0; --i) times.push_back(time - i * kStep);
  const std::vector<RootSample> roots = source.roots(clip, mode, times);

  TrackingCamera camera(settings);
  double heading = 0.0;
  for (std::size_t i = 0; i < roots.size(); ++i) {
    heading = heading_of(roots[i].rotation, heading);
    if (i == 0)
      camera.snap(roots[i].position + shift, heading);
    else
      camera.update(roots[i].position + shift, heading, times[i] - times[i - 1]);
  }
  return camera;
}

}  // namespace mocap::viewer
