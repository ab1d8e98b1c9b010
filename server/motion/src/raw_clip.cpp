#include "mocap/motion/raw_clip.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "cpu_clones.hpp"
#include "mocap/motion/angles.hpp"

namespace mocap::motion {
namespace {

[[noreturn]] void fail(const std::string& message) {
  throw std::invalid_argument("RawClip: " + message);
}

void check_layout(const Skeleton& skeleton, const AmcMotion& motion) {
  if (motion.channels_per_frame != skeleton.channel_count())
    fail("motion has " + std::to_string(motion.channels_per_frame) +
         " channels per frame but the skeleton has " + std::to_string(skeleton.channel_count()));
  const std::span<const std::size_t> offsets = skeleton.channel_offsets();
  if (!std::equal(offsets.begin(), offsets.end(), motion.channel_offset.begin(),
                  motion.channel_offset.end()))
    fail("motion channel offsets do not match the skeleton's bones and dofs");
  if (motion.frame_count == 0) fail("motion has no frames");
  if (motion.values.size() != motion.frame_count * motion.channels_per_frame)
    fail("motion has " + std::to_string(motion.values.size()) + " values, expected " +
         std::to_string(motion.frame_count) + " frames x " +
         std::to_string(motion.channels_per_frame) + " channels");
}

// Local spelling so that error messages do not depend on the parser's dof_name().
const char* channel_label(Dof dof) {
  switch (dof) {
    case Dof::rx:
      return "rx";
    case Dof::ry:
      return "ry";
    case Dof::rz:
      return "rz";
    case Dof::tx:
      return "tx";
    case Dof::ty:
      return "ty";
    case Dof::tz:
      return "tz";
    case Dof::l:
      return "l";
  }
  return "?";
}

void check_values(const Skeleton& skeleton, const AmcMotion& motion) {
  for (std::size_t index = 0; index < motion.values.size(); ++index) {
    if (std::isfinite(motion.values[index])) continue;
    const std::size_t frame = index / motion.channels_per_frame;
    const std::size_t channel = index % motion.channels_per_frame;
    std::size_t bone = 0;
    while (bone + 1 < skeleton.bone_count() && skeleton.channel_offsets()[bone + 1] <= channel)
      ++bone;
    fail("frame " + std::to_string(frame) + " (0-based), bone '" + skeleton.bone_name(bone) + "' " +
         channel_label(skeleton.channel_dofs()[channel]) + " is not finite");
  }
}

}  // namespace

RawClip::RawClip(const Skeleton& skeleton, const AmcMotion& motion, double fps)
    : fps_(fps),
      frame_count_(motion.frame_count),
      bone_count_(skeleton.bone_count()),
      angle_unit_(motion.angle),
      channel_dofs_(skeleton.channel_dofs().begin(), skeleton.channel_dofs().end()),
      channels_(motion.values) {
  if (!std::isfinite(fps) || fps <= 0.0)
    fail("fps must be finite and > 0, got " + std::to_string(fps));
  check_layout(skeleton, motion);
  check_values(skeleton, motion);

  poses_.resize(frame_count_ * bone_count_);
  for (std::size_t frame = 0; frame < frame_count_; ++frame) {
    const DofsToLocalJob job{
        &skeleton, motion.frame(frame), angle_unit_,
        std::span<LocalPose>(poses_).subspan(frame * bone_count_, bone_count_)};
    if (!job.Run()) fail("could not evaluate frame " + std::to_string(frame));
  }
  // q and -q are the same rotation; keeping each frame in the previous frame's hemisphere makes
  // the slerp arc between neighbours the short one.
  for (std::size_t frame = 1; frame < frame_count_; ++frame)
    for (std::size_t bone = 0; bone < bone_count_; ++bone) {
      const glm::dquat& previous = poses_[(frame - 1) * bone_count_ + bone].rotation;
      glm::dquat& current = poses_[frame * bone_count_ + bone].rotation;
      if (glm::dot(previous, current) < 0.0) current = -current;
    }
  arcs_.resize((frame_count_ - 1) * bone_count_);
  for (std::size_t index = 0; index < arcs_.size(); ++index)
    arcs_[index] = slerp_arc(poses_[index].rotation, poses_[index + bone_count_].rotation);
}

std::span<const LocalPose> RawClip::frame_pose(std::size_t frame) const {
  if (frame >= frame_count_) throw std::out_of_range("RawClip::frame_pose: frame out of range");
  return std::span<const LocalPose>(poses_).subspan(frame * bone_count_, bone_count_);
}

std::span<const double> RawClip::frame_channels(std::size_t frame) const {
  if (frame >= frame_count_) throw std::out_of_range("RawClip::frame_channels: frame out of range");
  return std::span<const double>(channels_).subspan(frame * channel_count(), channel_count());
}

std::span<const SlerpArc> RawClip::arcs(std::size_t frame) const {
  if (frame + 1 >= frame_count_) throw std::out_of_range("RawClip::arcs: frame out of range");
  return std::span<const SlerpArc>(arcs_).subspan(frame * bone_count_, bone_count_);
}

RawClip::Position RawClip::locate(double time) const noexcept {
  const std::size_t last = frame_count_ - 1;
  const double clamped = std::clamp(time, 0.0, duration());
  const double position = clamped * fps_;
  const auto frame = static_cast<std::size_t>(position);  // floor: position >= 0
  if (frame >= last) return {last, 0.0};
  // clamped * fps may round just below a whole frame; frame times are defined as i / fps.
  if (frame_time(frame + 1) == clamped) return {frame + 1, 0.0};
  if (frame_time(frame) == clamped) return {frame, 0.0};
  return {frame, position - static_cast<double>(frame)};
}

bool RawSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->bone_count();
}

MOCAP_CPU_CLONES bool RawSampleJob::Run() const {
  if (!Validate()) return false;
  const RawClip::Position at = clip->locate(time);
  const std::span<const LocalPose> from = clip->frame_pose(at.frame);
  if (at.blend == 0.0) {
    std::copy(from.begin(), from.end(), output.begin());
    return true;
  }
  const std::span<const LocalPose> to = clip->frame_pose(at.frame + 1);
  const std::span<const SlerpArc> arcs = clip->arcs(at.frame);
  const double u = at.blend;
  for (std::size_t bone = 0; bone < output.size(); ++bone) {
    const LocalPose& a = from[bone];
    const LocalPose& b = to[bone];
    LocalPose& result = output[bone];
    result.rotation = slerp_on_arc(a.rotation, b.rotation, arcs[bone], u);
    result.translation = a.translation + (b.translation - a.translation) * u;
    result.added_length = a.added_length + (b.added_length - a.added_length) * u;
  }
  return true;
}

bool RawDofSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->channel_count();
}

bool RawDofSampleJob::Run() const {
  if (!Validate()) return false;
  const RawClip::Position at = clip->locate(time);
  const std::span<const double> from = clip->frame_channels(at.frame);
  if (at.blend == 0.0) {
    std::copy(from.begin(), from.end(), output.begin());
    return true;
  }
  const std::span<const double> to = clip->frame_channels(at.frame + 1);
  const std::span<const Dof> dofs = clip->channel_dofs();
  const double u = at.blend;
  for (std::size_t channel = 0; channel < output.size(); ++channel) {
    const bool is_angle =
        dofs[channel] == Dof::rx || dofs[channel] == Dof::ry || dofs[channel] == Dof::rz;
    output[channel] = is_angle
                          ? interpolate_angle(from[channel], to[channel], u, clip->angle_unit())
                          : from[channel] + (to[channel] - from[channel]) * u;
  }
  return true;
}

}  // namespace mocap::motion
