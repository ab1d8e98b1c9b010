#pragma once
// What a fitted form keeps of the clip it was fitted to: the skeleton and the frame grid (frame
// f at f / fps). FittedClip and MultilevelClip are both built on it.

#include <cstddef>
#include <utility>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

class FrameGrid {
 public:
  const Skeleton& skeleton() const noexcept { return skeleton_; }
  AngleUnit angle_unit() const noexcept { return angle_unit_; }
  double fps() const noexcept { return fps_; }
  std::size_t frame_count() const noexcept { return frame_count_; }
  double frame_time(std::size_t frame) const noexcept { return static_cast<double>(frame) / fps_; }
  double duration() const noexcept { return frame_time(frame_count_ - 1); }
  std::size_t bone_count() const noexcept { return skeleton_.bone_count(); }

 protected:
  // Throws std::invalid_argument, naming `owner`, unless fps is finite and > 0, frame_count is
  // at least 2 and the angle unit is degrees or radians.
  FrameGrid(const char* owner, Skeleton skeleton, AngleUnit angle_unit, double fps,
            std::size_t frame_count);

  Skeleton skeleton_;
  AngleUnit angle_unit_;
  double fps_;
  std::size_t frame_count_;
};

}  // namespace mocap::motion
