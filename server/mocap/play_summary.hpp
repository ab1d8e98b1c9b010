#pragma once
// The one-line live pose summary printed by `mocap play`.

#include <cstddef>
#include <span>
#include <string>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/pose.hpp"

namespace mocap::cli {

class PlaySummary {
 public:
  explicit PlaySummary(const motion::AsfSkeleton& skeleton);

  // "wall 1.20 s | clip 1.200 s frame 144 | root x y z | foot height L 0.31 R 2.10"
  std::string line(double wall_time, double clip_time, std::size_t frame,
                   std::span<const motion::WorldPose> world) const;

 private:
  // Lowest tip of a foot (foot and toes bones; -1 when absent).
  double foot_height(std::span<const motion::WorldPose> world, int foot, int toes) const;

  int left_foot_, left_toes_, right_foot_, right_toes_;
};

}  // namespace mocap::cli
