#include "play_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace mocap::cli {

PlaySummary::PlaySummary(const motion::AsfSkeleton& skeleton)
    : left_foot_(skeleton.find_bone("lfoot")),
      left_toes_(skeleton.find_bone("ltoes")),
      right_foot_(skeleton.find_bone("rfoot")),
      right_toes_(skeleton.find_bone("rtoes")) {}

double PlaySummary::foot_height(std::span<const motion::WorldPose> world, int foot,
                                int toes) const {
  double lowest = std::numeric_limits<double>::quiet_NaN();
  for (const int bone : {foot, toes}) {
    if (bone < 0) continue;
    const double y = world[static_cast<std::size_t>(bone)].tip.y;
    lowest = std::isnan(lowest) ? y : std::min(lowest, y);
  }
  return lowest;
}

std::string PlaySummary::line(double wall_time, double clip_time, std::size_t frame,
                              std::span<const motion::WorldPose> world) const {
  const glm::dvec3& root = world[0].origin;
  char text[256];
  std::snprintf(text, sizeof text,
                "wall %7.2f s | clip %7.3f s frame %6zu | root %8.2f %8.2f %8.2f | "
                "foot height L %6.2f R %6.2f",
                wall_time, clip_time, frame, root.x, root.y, root.z,
                foot_height(world, left_foot_, left_toes_),
                foot_height(world, right_foot_, right_toes_));
  return text;
}

}  // namespace mocap::cli
