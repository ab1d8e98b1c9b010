#include "mocap/motion/multilevel_clip.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "channel_pose.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "world_joint_error.hpp"

namespace mocap::motion {
namespace {

void check_settings(const MultilevelClipSettings& s) {
  if (!(std::isfinite(s.tolerance) && s.tolerance > 0.0))
    throw std::invalid_argument(
        "fit_multilevel_clip: settings.tolerance must be finite and > 0 (ASF length units), got " +
        std::to_string(s.tolerance));
  if (!(std::isfinite(s.coarse_span_seconds) && s.coarse_span_seconds > 0.0))
    throw std::invalid_argument(
        "fit_multilevel_clip: settings.coarse_span_seconds must be finite and > 0, got " +
        std::to_string(s.coarse_span_seconds));
  if (s.max_levels < 1)
    throw std::invalid_argument("fit_multilevel_clip: settings.max_levels must be >= 1, got 0");
  if (!(std::isfinite(s.fit.smoothing) && s.fit.smoothing >= 0.0))
    throw std::invalid_argument(
        "fit_multilevel_clip: settings.fit.smoothing must be finite and >= 0, got " +
        std::to_string(s.fit.smoothing));
}

}  // namespace

MultilevelClip::MultilevelClip(Skeleton skeleton, AngleUnit angle_unit, double fps,
                               std::size_t frame_count, std::vector<MultilevelBSpline> channels,
                               MultilevelFitReport report)
    : skeleton_(std::move(skeleton)),
      angle_unit_(angle_unit),
      fps_(fps),
      frame_count_(frame_count),
      channels_(std::move(channels)),
      report_(std::move(report)) {
  if (!std::isfinite(fps_) || fps_ <= 0.0)
    throw std::invalid_argument("MultilevelClip: fps must be finite and > 0, got " +
                                std::to_string(fps_));
  if (frame_count_ < 2)
    throw std::invalid_argument("MultilevelClip: needs at least 2 frames, got " +
                                std::to_string(frame_count_));
  if (channels_.size() != skeleton_.channel_count())
    throw std::invalid_argument("MultilevelClip: " + std::to_string(channels_.size()) +
                                " channels for a skeleton with " +
                                std::to_string(skeleton_.channel_count()) + " channels");
  for (std::size_t c = 0; c < channels_.size(); ++c)
    if (channels_[c].level_count() == 0)
      throw std::invalid_argument("MultilevelClip: channels[" + std::to_string(c) +
                                  "] has no levels");
}

std::size_t MultilevelClip::max_level_count() const noexcept {
  std::size_t most = 0;
  for (const MultilevelBSpline& c : channels_) most = std::max(most, c.level_count());
  return most;
}

MultilevelClip MultilevelClip::with_channel(std::size_t c, MultilevelBSpline channel) const {
  if (c >= channels_.size())
    throw std::invalid_argument("channel " + std::to_string(c) + " out of range (clip has " +
                                std::to_string(channels_.size()) + " channels)");
  const double slack = 1e-9 * std::max(1.0, duration());
  if (channel.level_count() == 0 || std::abs(channel.t0() - channels_[c].t0()) > slack ||
      std::abs(channel.t1() - channels_[c].t1()) > slack)
    throw std::invalid_argument("channel " + std::to_string(c) +
                                ": replacement must have levels over the clip's domain");
  MultilevelClip copy = *this;
  copy.channels_[c] = std::move(channel);
  copy.report_.channels[c].levels = copy.channels_[c].level_count();
  copy.report_.channels[c].control_points = copy.channels_[c].control_point_count();
  return copy;
}

MultilevelClip fit_multilevel_clip(const Skeleton& skeleton, const RawClip& clip,
                                   const MultilevelClipSettings& settings) {
  check_settings(settings);
  const std::size_t frames = clip.frame_count();
  const std::size_t channel_count = skeleton.channel_count();
  const std::size_t bones = skeleton.bone_count();
  if (frames < 2)
    throw std::invalid_argument("fit_multilevel_clip: the clip has " + std::to_string(frames) +
                                " frame(s); fitting needs at least 2");
  if (clip.channel_count() != channel_count || clip.bone_count() != bones)
    throw std::invalid_argument(
        "fit_multilevel_clip: the clip has " + std::to_string(clip.channel_count()) +
        " channels and " + std::to_string(clip.bone_count()) + " bones but the skeleton has " +
        std::to_string(channel_count) + " channels and " + std::to_string(bones) + " bones");
  if (channel_count == 0)
    throw std::invalid_argument("fit_multilevel_clip: the skeleton has no channels");

  const AngleUnit unit = clip.angle_unit();
  std::vector<std::vector<double>> samples(channel_count, std::vector<double>(frames));
  for (std::size_t f = 0; f < frames; ++f) {
    const std::span<const double> values = clip.frame_channels(f);
    for (std::size_t c = 0; c < channel_count; ++c) samples[c][f] = values[c];
  }
  for (std::size_t c = 0; c < channel_count; ++c)
    if (is_angle(skeleton.channel_dofs()[c])) unwrap_angles_in_place(samples[c], full_turn(unit));
  const double dt = 1.0 / clip.fps();
  auto channel_samples = [&](std::size_t c) { return UniformSamples{0.0, dt, samples[c]}; };

  const double duration = clip.duration();
  const auto coarse_spans =
      static_cast<std::size_t>(std::max(1.0, std::round(duration / settings.coarse_span_seconds)));
  const std::size_t coarse = std::max<std::size_t>(4, std::min(coarse_spans + 3, frames));

  const std::size_t joint_count = bones + 1;
  const std::vector<glm::dvec3> raw_joints = detail::raw_clip_joints(skeleton, clip);
  const std::vector<double> lever = detail::channel_lever_arms(skeleton, unit);

  std::vector<MultilevelBSpline> fits(channel_count);
  std::vector<std::vector<double>> current(channel_count, std::vector<double>(frames, 0.0));
  std::vector<bool> exact(channel_count, false);
  auto refresh = [&](std::size_t c) {
    const CubicBSpline& newest = fits[c].level(fits[c].level_count() - 1);
    for (std::size_t f = 0; f < frames; ++f) current[c][f] += newest.value(clip.frame_time(f));
  };
  auto add_level = [&](std::size_t c) {
    const std::size_t k = fits[c].level_count();
    if (!exact[c] && k < settings.max_levels && k < 48 &&
        fits[c].add_residual_level(channel_samples(c), multilevel_control_points(coarse, k),
                                   settings.fit)) {
      refresh(c);
      return true;
    }
    if (exact[c]) return false;
    fits[c].add_interpolating_level(channel_samples(c));
    exact[c] = true;
    refresh(c);
    return true;
  };
  for (std::size_t c = 0; c < channel_count; ++c) add_level(c);

  std::vector<LocalPose> local(bones);
  std::vector<WorldPose> world(bones);
  std::vector<glm::dvec3> joints(joint_count);
  std::vector<double> frame_errors(frames);
  auto measure = [&](double* sum_of_squares) {
    for (std::size_t f = 0; f < frames; ++f) {
      detail::local_poses_from_channels(
          skeleton, unit, [&](std::size_t c) { return current[c][f]; }, local, false);
      LocalToWorldJob{&skeleton, local, world}.Run();
      detail::world_joints(world, joints);
      double worst = 0.0;
      for (std::size_t j = 0; j < joint_count; ++j) {
        const glm::dvec3 d = joints[j] - raw_joints[f * joint_count + j];
        const double squared = glm::dot(d, d);
        if (sum_of_squares != nullptr) *sum_of_squares += squared;
        worst = std::max(worst, std::sqrt(squared));
      }
      frame_errors[f] = worst;
    }
  };

  std::size_t rounds = 0;
  std::vector<double> demand(channel_count);
  for (;;) {
    ++rounds;
    measure(nullptr);
    std::fill(demand.begin(), demand.end(), 0.0);
    bool failing = false;
    for (std::size_t f = 0; f < frames; ++f) {
      if (frame_errors[f] <= settings.tolerance) continue;
      failing = true;
      const double ratio = frame_errors[f] / settings.tolerance;
      double largest = 0.0;
      for (std::size_t c = 0; c < channel_count; ++c)
        largest = std::max(largest, lever[c] * std::abs(current[c][f] - samples[c][f]));
      for (std::size_t c = 0; c < channel_count; ++c) {
        const double share =
            largest > 0.0 ? lever[c] * std::abs(current[c][f] - samples[c][f]) / largest : 1.0;
        demand[c] = std::max(demand[c], ratio * share);
      }
    }
    if (!failing) break;
    bool changed = false;
    for (std::size_t c = 0; c < channel_count; ++c)
      if (demand[c] > 1.0 && add_level(c)) changed = true;
    if (!changed) break;  // every blamed channel is already exact
  }

  double sum_of_squares = 0.0;
  measure(&sum_of_squares);
  MultilevelFitReport report;
  report.tolerance = settings.tolerance;
  report.frame_count = frames;
  report.coarse_control_points = coarse;
  report.rounds = rounds;
  report.max_tip_error = *std::max_element(frame_errors.begin(), frame_errors.end());
  report.rms_tip_error = std::sqrt(sum_of_squares / static_cast<double>(frames * joint_count));
  if (report.max_tip_error > settings.tolerance)
    throw std::runtime_error("fit_multilevel_clip: refinement ended with a world error of " +
                             std::to_string(report.max_tip_error) + " > tolerance " +
                             std::to_string(settings.tolerance));
  for (std::size_t c = 0; c < channel_count; ++c) {
    MultilevelChannelReport ch;
    ch.levels = fits[c].level_count();
    ch.control_points = fits[c].control_point_count();
    ch.max_error = max_abs_error(fits[c], channel_samples(c));
    ch.interpolated = exact[c];
    report.control_points += ch.control_points;
    report.channels.push_back(ch);
  }
  report.bone_levels.assign(bones, 0);
  for (std::size_t b = 0; b < bones; ++b) {
    const BoneConstants& bone = skeleton.bone(b);
    for (std::size_t k = 0; k < bone.channel_count; ++k)
      report.bone_levels[b] =
          std::max(report.bone_levels[b], report.channels[bone.channel_offset + k].levels);
  }
  return MultilevelClip(skeleton, unit, clip.fps(), frames, std::move(fits), std::move(report));
}

std::size_t find_channel(const Skeleton& skeleton, const std::string& bone_name, Dof dof) {
  const int b = skeleton.find_bone(bone_name);
  if (b < 0) throw std::invalid_argument("no bone named '" + bone_name + "' in the skeleton");
  const BoneConstants& bone = skeleton.bone(static_cast<std::size_t>(b));
  for (std::size_t k = 0; k < bone.channel_count; ++k)
    if (skeleton.channel_dofs()[bone.channel_offset + k] == dof) return bone.channel_offset + k;
  throw std::invalid_argument("bone '" + bone_name + "' has no " + dof_name(dof) + " channel");
}

MultilevelClip offset_low_band(const MultilevelClip& clip, std::size_t channel, double offset) {
  if (channel >= clip.channel_count())
    throw std::invalid_argument("channel " + std::to_string(channel) + " out of range");
  return clip.with_channel(channel, offset_low_band(clip.channels()[channel], offset));
}

MultilevelClip scale_low_band(const MultilevelClip& clip, std::size_t channel, std::size_t split,
                              double factor, double pivot) {
  if (channel >= clip.channel_count())
    throw std::invalid_argument("channel " + std::to_string(channel) + " out of range");
  const MultilevelBSpline& c = clip.channels()[channel];
  // A channel with fewer levels than `split` is all low band.
  return clip.with_channel(channel,
                           scale_low_band(c, std::min(split, c.level_count()), factor, pivot));
}

MultilevelClip transplant_high_bands(const MultilevelClip& low, const MultilevelClip& high,
                                     std::size_t split) {
  if (low.channel_count() != high.channel_count())
    throw std::invalid_argument("transplant_high_bands: clips have " +
                                std::to_string(low.channel_count()) + " and " +
                                std::to_string(high.channel_count()) + " channels");
  for (std::size_t c = 0; c < low.channel_count(); ++c)
    if (low.skeleton().channel_dofs()[c] != high.skeleton().channel_dofs()[c])
      throw std::invalid_argument("transplant_high_bands: channel " + std::to_string(c) + " is " +
                                  dof_name(low.skeleton().channel_dofs()[c]) + " in one clip and " +
                                  dof_name(high.skeleton().channel_dofs()[c]) + " in the other");
  MultilevelClip result = low;
  for (std::size_t c = 0; c < low.channel_count(); ++c)
    result =
        result.with_channel(c, transplant_high_bands(low.channels()[c], high.channels()[c], split));
  return result;
}

bool MultilevelSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->bone_count();
}

bool MultilevelSampleJob::Run() const {
  if (!Validate()) return false;
  const std::span<const MultilevelBSpline> channels = clip->channels();
  const double t = std::clamp(time, 0.0, clip->duration());
  detail::local_poses_from_channels(
      clip->skeleton(), clip->angle_unit(),
      [&](std::size_t c) {
        return level_weights.empty() ? channels[c].value(t) : channels[c].value(t, level_weights);
      },
      output, /*skip_root=*/false);
  return true;
}

bool MultilevelDofSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->channel_count();
}

bool MultilevelDofSampleJob::Run() const {
  if (!Validate()) return false;
  const std::span<const MultilevelBSpline> channels = clip->channels();
  const double t = std::clamp(time, 0.0, clip->duration());
  for (std::size_t c = 0; c < channels.size(); ++c)
    output[c] = level_weights.empty() ? channels[c].value(t) : channels[c].value(t, level_weights);
  return true;
}

}  // namespace mocap::motion
