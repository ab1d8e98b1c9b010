#pragma once
// Motion trails: where the feet and the root were over the last `window` seconds, sampled on a
// fixed grid of clip times (rate Hz) so playing on only asks the server for the samples that
// entered the window, and the same time always gives the same trail.

#include <map>
#include <vector>

#include <glm/glm.hpp>

namespace mocap::viewer {

class TrailHistory {
 public:
  TrailHistory(double window_s = 0.0, double rate_hz = 60.0);

  bool enabled() const { return window_s_ > 0.0; }
  double window() const { return window_s_; }
  void set_window(double window_s) { window_s_ = window_s; }
  // Grid times in [now - window, now] not held yet (none below `earliest`: raw and fit clips
  // have no time before 0). Forgets the samples that left the window.
  std::vector<double> missing_times(double now, double earliest);
  void add(double time, std::vector<glm::dvec3> points);
  void clear() { samples_.clear(); }
  // One path per point, oldest first, ending at `now_points` (the current pose).
  std::vector<std::vector<glm::vec3>> paths(const std::vector<glm::dvec3>& now_points) const;

 private:
  double window_s_;
  double rate_hz_;
  std::map<long, std::vector<glm::dvec3>> samples_;  // grid index -> points
};

}  // namespace mocap::viewer
