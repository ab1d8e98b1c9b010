#include "mocap/motion/frame_grid.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mocap::motion {

FrameGrid::FrameGrid(const char* owner, Skeleton skeleton, AngleUnit angle_unit, double fps,
                     std::size_t frame_count)
    : skeleton_(std::move(skeleton)),
      angle_unit_(angle_unit),
      fps_(fps),
      frame_count_(frame_count) {
  if (!std::isfinite(fps_) || fps_ <= 0.0)
    throw std::invalid_argument(std::string(owner) + ": fps must be finite and > 0, got " +
                                std::to_string(fps_));
  if (frame_count_ < 2)
    throw std::invalid_argument(std::string(owner) + ": needs at least 2 frames, got " +
                                std::to_string(frame_count_));
  if (angle_unit_ != AngleUnit::degrees && angle_unit_ != AngleUnit::radians)
    throw std::invalid_argument(std::string(owner) + ": unknown angle unit");
}

}  // namespace mocap::motion
