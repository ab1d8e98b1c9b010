#pragma once
// A motion clip played back from its AMC frames, sampled at any time.
//
// Frame i is at t = i / fps. Between frames, bone rotations follow the slerp arc between the
// two frames' local rotations and translations are blended linearly; times outside
// [0, duration] are clamped. Everything the samplers need is precomputed at construction.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

class RawClip {
 public:
  static constexpr double kDefaultFps = 120.0;  // no AMC file carries a rate; CMU/HDM05 use 120

  // Throws std::invalid_argument when the motion does not match the skeleton's channel layout,
  // has no frames or non-finite values (naming frame and channel), or fps is not positive.
  RawClip(const Skeleton& skeleton, const AmcMotion& motion, double fps = kDefaultFps);
  static RawClip build(const Skeleton& skeleton, const AmcMotion& motion,
                       double fps = kDefaultFps) {
    return RawClip(skeleton, motion, fps);
  }

  double fps() const noexcept { return fps_; }
  std::size_t frame_count() const noexcept { return frame_count_; }
  double frame_time(std::size_t frame) const noexcept { return static_cast<double>(frame) / fps_; }
  double duration() const noexcept { return frame_time(frame_count_ - 1); }
  std::size_t bone_count() const noexcept { return bone_count_; }
  std::size_t channel_count() const noexcept { return channel_dofs_.size(); }
  AngleUnit angle_unit() const noexcept { return angle_unit_; }
  std::span<const Dof> channel_dofs() const noexcept { return channel_dofs_; }

  // Local pose of a frame as DofsToLocalJob computes it, except that each rotation may be
  // negated (the same rotation) so that neighbouring frames lie in the same hemisphere.
  std::span<const LocalPose> frame_pose(std::size_t frame) const;
  std::span<const double> frame_channels(std::size_t frame) const;  // as in the AMC

  // Where a time falls: frame `frame` blended towards frame + 1 by `blend` in [0, 1). Clamps to
  // [0, duration]; a time equal to frame_time(i) gives exactly {i, 0}.
  struct Position {
    std::size_t frame = 0;
    double blend = 0.0;
  };
  Position locate(double time) const noexcept;

  // Slerp arc from frame f to f + 1 for each bone.
  SlerpArc arc(std::size_t frame, std::size_t bone) const;

  // The same arcs as two arrays per frame, each bone_count() rounded up to a multiple of 4 long
  // (padding: theta 0, inv_sin_theta 0), so RawSampleJob reads them four bones at a time.
  const double* arc_thetas(std::size_t frame) const noexcept {
    return arc_thetas_.data() + frame * arc_stride_;
  }
  const double* arc_inv_sins(std::size_t frame) const noexcept {
    return arc_inv_sins_.data() + frame * arc_stride_;
  }

 private:
  double fps_;
  std::size_t frame_count_ = 0;
  std::size_t bone_count_ = 0;
  AngleUnit angle_unit_ = AngleUnit::degrees;
  std::vector<Dof> channel_dofs_;
  std::vector<double> channels_;  // frame-major, AMC values
  std::vector<LocalPose> poses_;  // frame-major
  std::size_t arc_stride_ = 0;
  std::vector<double> arc_thetas_, arc_inv_sins_;  // frame-major, frame_count - 1 frames
};

// Local pose of every bone at `time` seconds.
struct RawSampleJob {
  const RawClip* clip = nullptr;
  double time = 0.0;            // finite; clamped to [0, duration]
  std::span<LocalPose> output;  // clip->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Channel values at `time` seconds, in the AMC's layout and units. Angle channels turn the
// shortest way round between frames (interpolate_angle); other channels blend linearly.
struct RawDofSampleJob {
  const RawClip* clip = nullptr;
  double time = 0.0;         // finite; clamped to [0, duration]
  std::span<double> output;  // clip->channel_count()

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
