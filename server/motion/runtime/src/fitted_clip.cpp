#include "mocap/motion/fitted_clip.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include <glm/gtc/quaternion.hpp>

#include "axis_quaternion.hpp"
#include "fast_sincos.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {

using detail::dof_axis;
using detail::rotate_about_axis;

FittedClip::FittedClip(Skeleton skeleton, AngleUnit angle_unit, double fps, std::size_t frame_count,
                       QuantizedChannels channels, FitReport report)
    : FrameGrid("FittedClip", std::move(skeleton), angle_unit, fps, frame_count),
      channels_(std::move(channels)),
      report_(std::move(report)) {
  if (channels_.channel_count() != skeleton_.channel_count())
    throw std::invalid_argument("FittedClip: " + std::to_string(channels_.channel_count()) +
                                " channel splines for a skeleton with " +
                                std::to_string(skeleton_.channel_count()) + " channels");
  if (std::abs(channels_.duration() - duration()) > 1e-9 * std::max(1.0, duration()))
    throw std::invalid_argument(
        "FittedClip: the channels span " + std::to_string(channels_.duration()) + " s but " +
        std::to_string(frame_count_) + " frames at " + std::to_string(fps_) + " fps last " +
        std::to_string(duration()) + " s");
  const std::span<const Dof> dofs = skeleton_.channel_dofs();
  for (const int bone_index : skeleton_.evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = skeleton_.bone(index);
    BonePlan plan;
    plan.bone = index;
    plan.root = bone.parent < 0;
    plan.channel_offset = bone.channel_offset;
    plan.channel_count = bone.channel_count;
    plan.axis = glm::mat3_cast(bone.axis);
    if (!plan.root) {
      plan.parent = static_cast<std::size_t>(bone.parent);
      const BoneConstants& parent = skeleton_.bone(plan.parent);
      plan.parent_direction = parent.direction;
      plan.translation_base = parent.direction * parent.length;
    }
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const Dof dof = dofs[bone.channel_offset + k];
      if (dof == Dof::tx || dof == Dof::ty || dof == Dof::tz) plan.has_translation = true;
    }
    plan_.push_back(plan);
  }
  const double half = angle_unit_ == AngleUnit::degrees ? std::numbers::pi / 360.0 : 0.5;
  for (std::size_t c = 0; c < channels_.channel_count(); ++c) {
    const QuantizedChannel& channel = channels_.channel(c);
    const double scale = is_angle(dofs[c]) ? half : 1.0;
    const double step = channel.bits == 0 ? 0.0 : static_cast<double>(channel.step);
    affine_.push_back({scale * static_cast<double>(channel.minimum), scale * step});
  }
  build_fast_form();
}

bool FittedSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->bone_count() &&
         (rates.empty() || rates.size() == output.size());
}

namespace {

// (cos, sin * e_axis) * q and its derivative, for a half angle changing at `half_rate`.
void apply_with_rate(int axis, detail::SinCos sc, double half_rate, glm::dquat& rotation,
                     glm::dquat& rate) noexcept {
  const detail::SinCos derivative{.sin = sc.cos * half_rate, .cos = -sc.sin * half_rate};
  rate = rotate_about_axis(axis, sc, rate) + rotate_about_axis(axis, derivative, rotation);
  rotation = rotate_about_axis(axis, sc, rotation);
}

}  // namespace

// Same equations as DofsToLocalJob (docs/conventions.md): the Euler factors as quaternions from
// half angles, and axis * R * axis^-1 as R's vector part turned by the axis matrix.
bool FittedSampleJob::Run() const {
  if (!Validate()) return false;
  const QuantizedChannels& channels = clip->channels_;
  const std::span<const Dof> dofs = clip->skeleton_.channel_dofs();
  const double t = std::clamp(time, 0.0, clip->duration());
  const std::span<const FittedClip::ChannelAffine> affine = clip->affine_;
  const auto value = [&](std::size_t c) {
    return affine[c].offset + affine[c].scale * channels.blend(c, t);
  };
  const auto rate_of = [&](std::size_t c) { return affine[c].scale * channels.blend_rate(c, t); };
  const bool with_rates = !rates.empty();
  // axis * q * axis^-1: q's vector part turned by the axis matrix.
  const auto turned = [](const glm::dmat3& axis, const glm::dquat& q) {
    const glm::dvec3 vector = axis * glm::dvec3(q.x, q.y, q.z);
    return glm::dquat(q.w, vector.x, vector.y, vector.z);
  };
  for (const FittedClip::BonePlan& plan : clip->plan_) {
    LocalPose& local = output[plan.bone];
    glm::dvec3 translation(0.0), translation_rate(0.0);
    glm::dvec3 root_half_angles(0.0), root_half_rates(0.0);
    glm::dquat rotation(1.0, 0.0, 0.0, 0.0);
    glm::dquat rotation_rate(0.0, 0.0, 0.0, 0.0);
    double added_length = 0.0, added_length_rate = 0.0;
    for (std::size_t k = 0; k < plan.channel_count; ++k) {
      const std::size_t c = plan.channel_offset + k;
      const Dof dof = dofs[c];
      const double rate = with_rates ? rate_of(c) : 0.0;
      if (is_angle(dof)) {
        const double half_angle = value(c);
        if (plan.root) {
          root_half_angles[dof_axis(dof)] += half_angle;
          root_half_rates[dof_axis(dof)] += rate;
        } else if (with_rates) {
          apply_with_rate(dof_axis(dof), detail::fast_sincos(half_angle), rate, rotation,
                          rotation_rate);
        } else {  // first listed dof is applied first, i.e. is the rightmost factor
          rotation = rotate_about_axis(dof_axis(dof), detail::fast_sincos(half_angle), rotation);
        }
      } else if (dof == Dof::l) {
        added_length += value(c);
        added_length_rate += rate;
      } else {
        translation[dof_axis(dof)] += value(c);
        translation_rate[dof_axis(dof)] += rate;
      }
    }
    local.added_length = added_length;
    if (plan.root) {
      const RootConstants& root = clip->skeleton_.root();
      for (const char letter : root.axis_order) {
        const int axis = axis_index(letter);
        if (with_rates)
          apply_with_rate(axis, detail::fast_sincos(root_half_angles[axis]), root_half_rates[axis],
                          rotation, rotation_rate);
        else
          rotation = rotate_about_axis(axis, detail::fast_sincos(root_half_angles[axis]), rotation);
      }
      local.rotation = root.orientation * rotation;
      local.translation = root.position + translation;
      if (with_rates)
        rates[plan.bone] = {root.orientation * rotation_rate, translation_rate, added_length_rate};
    } else {
      local.rotation = turned(plan.axis, rotation);
      local.translation =
          plan.translation_base + plan.parent_direction * output[plan.parent].added_length;
      if (plan.has_translation) local.translation += plan.axis * translation;
      if (with_rates)
        rates[plan.bone] = {
            turned(plan.axis, rotation_rate),
            plan.parent_direction * rates[plan.parent].added_length + plan.axis * translation_rate,
            added_length_rate};
    }
  }
  return true;
}

bool FittedDofSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->channel_count() &&
         (rates.empty() || rates.size() == output.size());
}

bool FittedDofSampleJob::Run() const {
  if (!Validate()) return false;
  const QuantizedChannels& channels = clip->channels();
  const double t = std::clamp(time, 0.0, clip->duration());
  for (std::size_t c = 0; c < channels.channel_count(); ++c) output[c] = channels.value(c, t);
  if (!rates.empty())
    for (std::size_t c = 0; c < channels.channel_count(); ++c) rates[c] = channels.rate(c, t);
  return true;
}

}  // namespace mocap::motion
