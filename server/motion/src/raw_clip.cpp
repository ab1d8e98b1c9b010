#include "mocap/motion/raw_clip.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "cpu_clones.hpp"
#include "lanes.hpp"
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

// One bone of RawSampleJob: the rotation by the slerp weights, translation and added length
// (four neighbouring doubles) by u. A function, not a lambda, so that it is always inlined
// (lanes.hpp: four-lane values never cross a real call).
[[gnu::always_inline]] inline void blend_bone(const LocalPose& a, const LocalPose& b,
                                              LocalPose& result, detail::Lanes4 from_weight,
                                              detail::Lanes4 to_weight, detail::Lanes4 u4) {
  using namespace detail;
  store_quat(result.rotation,
             from_weight * quat_lanes(a.rotation) + to_weight * quat_lanes(b.rotation));
  const Lanes4 a_rest = load4(&a.translation.x);
  const Lanes4 b_rest = load4(&b.translation.x);
  store4(&result.translation.x, a_rest + (b_rest - a_rest) * u4);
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
  arc_stride_ = (bone_count_ + 3) / 4 * 4;
  arc_thetas_.assign((frame_count_ - 1) * arc_stride_, 0.0);
  arc_inv_sins_.assign(arc_thetas_.size(), 0.0);
  for (std::size_t frame = 0; frame + 1 < frame_count_; ++frame)
    for (std::size_t bone = 0; bone < bone_count_; ++bone) {
      const std::size_t index = frame * bone_count_ + bone;
      const SlerpArc arc = slerp_arc(poses_[index].rotation, poses_[index + bone_count_].rotation);
      arc_thetas_[frame * arc_stride_ + bone] = arc.theta;
      arc_inv_sins_[frame * arc_stride_ + bone] = arc.inv_sin_theta;
    }
}

std::span<const LocalPose> RawClip::frame_pose(std::size_t frame) const {
  if (frame >= frame_count_) throw std::out_of_range("RawClip::frame_pose: frame out of range");
  return std::span<const LocalPose>(poses_).subspan(frame * bone_count_, bone_count_);
}

std::span<const double> RawClip::frame_channels(std::size_t frame) const {
  if (frame >= frame_count_) throw std::out_of_range("RawClip::frame_channels: frame out of range");
  return std::span<const double>(channels_).subspan(frame * channel_count(), channel_count());
}

SlerpArc RawClip::arc(std::size_t frame, std::size_t bone) const {
  if (frame + 1 >= frame_count_ || bone >= bone_count_)
    throw std::out_of_range("RawClip::arc: frame or bone out of range");
  return {arc_thetas(frame)[bone], arc_inv_sins(frame)[bone]};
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
  using detail::Lanes4;
  const std::span<const LocalPose> to = clip->frame_pose(at.frame + 1);
  const double* thetas = clip->arc_thetas(at.frame);
  const double* inv_sins = clip->arc_inv_sins(at.frame);
  const double u = at.blend;
  const Lanes4 u4 = detail::broadcast(u);
  const Lanes4 rest4 = detail::broadcast(1.0 - u);
  // Four bones at a time: the slerp weights (slerp_on_arc's, lane by lane), then each bone's
  // rotation, and its translation and added length as four neighbouring doubles.
  static_assert(sizeof(glm::dquat) == 4 * sizeof(double));
  static_assert(offsetof(LocalPose, added_length) == offsetof(LocalPose, translation) + 24);
  for (std::size_t first = 0; first < output.size(); first += 4) {
    const Lanes4 theta = detail::load4(thetas + first);
    const Lanes4 inv_sin = detail::load4(inv_sins + first);
    Lanes4 weight_from = detail::sin_small(rest4 * theta) * inv_sin;
    Lanes4 weight_to = detail::sin_small(u4 * theta) * inv_sin;
    const detail::LaneMask4 linear = inv_sin == 0.0;
    weight_from = linear ? rest4 : weight_from;
    weight_to = linear ? u4 : weight_to;
    const detail::LaneMask4 wide = theta > detail::kSinSmallLimit;
    if (wide[0] | wide[1] | wide[2] | wide[3])
      for (int lane = 0; lane < 4; ++lane)
        if (wide[lane]) {
          weight_from[lane] = std::sin((1.0 - u) * theta[lane]) * inv_sin[lane];
          weight_to[lane] = std::sin(u * theta[lane]) * inv_sin[lane];
        }
    if (first + 4 <= output.size()) {
      // Each weight spread across a register by a shuffle, not through memory.
      const std::size_t b = first;
      blend_bone(from[b], to[b], output[b], detail::splat<0>(weight_from),
                 detail::splat<0>(weight_to), u4);
      blend_bone(from[b + 1], to[b + 1], output[b + 1], detail::splat<1>(weight_from),
                 detail::splat<1>(weight_to), u4);
      blend_bone(from[b + 2], to[b + 2], output[b + 2], detail::splat<2>(weight_from),
                 detail::splat<2>(weight_to), u4);
      blend_bone(from[b + 3], to[b + 3], output[b + 3], detail::splat<3>(weight_from),
                 detail::splat<3>(weight_to), u4);
    } else {
      for (std::size_t b = first; b < output.size(); ++b)
        blend_bone(from[b], to[b], output[b], detail::broadcast(weight_from[b - first]),
                   detail::broadcast(weight_to[b - first]), u4);
    }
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
