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
    : FrameGrid("MultilevelClip", std::move(skeleton), angle_unit, fps, frame_count),
      channels_(std::move(channels)),
      report_(std::move(report)) {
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

namespace {

void check_fit_inputs(const Skeleton& skeleton, const RawClip& clip) {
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
}

// One run of the multilevel fit: each channel starts with a coarse level, then every round adds
// a finer level to the channels blamed for the frames whose world error exceeds the tolerance,
// until every frame is within it or every blamed channel interpolates its samples exactly.
class MultilevelFit {
 public:
  MultilevelFit(const Skeleton& skeleton, const RawClip& clip,
                const MultilevelClipSettings& settings)
      : skeleton_(skeleton),
        clip_(clip),
        settings_(settings),
        frames_(clip.frame_count()),
        channel_count_(skeleton.channel_count()),
        joint_count_(skeleton.bone_count() + 1),
        samples_(channel_count_, std::vector<double>(frames_)),
        raw_joints_(detail::raw_clip_joints(skeleton, clip)),
        lever_(detail::channel_lever_arms(skeleton, clip.angle_unit())),
        fits_(channel_count_),
        current_(channel_count_, std::vector<double>(frames_, 0.0)),
        exact_(channel_count_, false),
        local_(skeleton.bone_count()),
        world_(skeleton.bone_count()),
        joints_(joint_count_),
        frame_errors_(frames_) {
    // Channel-major samples, angles unwrapped so no level swings through a +-180 jump.
    for (std::size_t f = 0; f < frames_; ++f) {
      const std::span<const double> values = clip.frame_channels(f);
      for (std::size_t c = 0; c < channel_count_; ++c) samples_[c][f] = values[c];
    }
    for (std::size_t c = 0; c < channel_count_; ++c)
      if (is_angle(skeleton.channel_dofs()[c]))
        unwrap_angles_in_place(samples_[c], full_turn(clip.angle_unit()));
    const auto coarse_spans = static_cast<std::size_t>(
        std::max(1.0, std::round(clip.duration() / settings.coarse_span_seconds)));
    coarse_ = std::max<std::size_t>(4, std::min(coarse_spans + 3, frames_));
  }

  MultilevelClip run() {
    for (std::size_t c = 0; c < channel_count_; ++c) add_level(c);
    std::size_t rounds = 0;
    std::vector<double> demand(channel_count_);
    for (;;) {
      ++rounds;
      measure(nullptr);
      if (!blame_failing_frames(demand)) break;
      bool changed = false;
      for (std::size_t c = 0; c < channel_count_; ++c)
        if (demand[c] > 1.0 && add_level(c)) changed = true;
      if (!changed) break;  // every blamed channel is already exact
    }
    return finished(rounds);
  }

 private:
  UniformSamples channel_samples(std::size_t c) const {
    return UniformSamples{0.0, 1.0 / clip_.fps(), samples_[c]};
  }

  // A finer residual level for channel c, or (past the level limits, or when the residual fit
  // fails) the interpolating one; false once the channel is exact.
  bool add_level(std::size_t c) {
    const std::size_t k = fits_[c].level_count();
    if (!exact_[c] && k < settings_.max_levels && k < 48 &&
        fits_[c].add_residual_level(channel_samples(c), multilevel_control_points(coarse_, k),
                                    settings_.fit)) {
      refresh(c);
      return true;
    }
    if (exact_[c]) return false;
    fits_[c].add_interpolating_level(channel_samples(c));
    exact_[c] = true;
    refresh(c);
    return true;
  }

  void refresh(std::size_t c) {
    const CubicBSpline& newest = fits_[c].level(fits_[c].level_count() - 1);
    for (std::size_t f = 0; f < frames_; ++f) current_[c][f] += newest.value(clip_.frame_time(f));
  }

  // World error of every frame (worst joint) into frame_errors_; the sum of squared joint
  // errors into *sum_of_squares when given.
  void measure(double* sum_of_squares) {
    for (std::size_t f = 0; f < frames_; ++f) {
      detail::local_poses_from_channels(
          skeleton_, clip_.angle_unit(), [&](std::size_t c) { return current_[c][f]; }, local_,
          false);
      LocalToWorldJob{&skeleton_, local_, world_}.Run();
      detail::world_joints(world_, joints_);
      double worst = 0.0;
      for (std::size_t j = 0; j < joint_count_; ++j) {
        const glm::dvec3 d = joints_[j] - raw_joints_[f * joint_count_ + j];
        const double squared = glm::dot(d, d);
        if (sum_of_squares != nullptr) *sum_of_squares += squared;
        worst = std::max(worst, std::sqrt(squared));
      }
      frame_errors_[f] = worst;
    }
  }

  // demand[c]: at each failing frame, error / tolerance times channel c's share of the largest
  // lever-weighted residual. False when no frame fails.
  bool blame_failing_frames(std::vector<double>& demand) const {
    std::fill(demand.begin(), demand.end(), 0.0);
    bool failing = false;
    for (std::size_t f = 0; f < frames_; ++f) {
      if (frame_errors_[f] <= settings_.tolerance) continue;
      failing = true;
      const double ratio = frame_errors_[f] / settings_.tolerance;
      double largest = 0.0;
      for (std::size_t c = 0; c < channel_count_; ++c)
        largest = std::max(largest, lever_[c] * std::abs(current_[c][f] - samples_[c][f]));
      for (std::size_t c = 0; c < channel_count_; ++c) {
        const double share =
            largest > 0.0 ? lever_[c] * std::abs(current_[c][f] - samples_[c][f]) / largest : 1.0;
        demand[c] = std::max(demand[c], ratio * share);
      }
    }
    return failing;
  }

  MultilevelClip finished(std::size_t rounds) {
    double sum_of_squares = 0.0;
    measure(&sum_of_squares);
    MultilevelFitReport report;
    report.tolerance = settings_.tolerance;
    report.frame_count = frames_;
    report.coarse_control_points = coarse_;
    report.rounds = rounds;
    report.max_tip_error = *std::max_element(frame_errors_.begin(), frame_errors_.end());
    report.rms_tip_error = std::sqrt(sum_of_squares / static_cast<double>(frames_ * joint_count_));
    if (report.max_tip_error > settings_.tolerance)
      throw std::runtime_error("fit_multilevel_clip: refinement ended with a world error of " +
                               std::to_string(report.max_tip_error) + " > tolerance " +
                               std::to_string(settings_.tolerance));
    for (std::size_t c = 0; c < channel_count_; ++c) {
      MultilevelChannelReport ch;
      ch.levels = fits_[c].level_count();
      ch.control_points = fits_[c].control_point_count();
      ch.max_error = max_abs_error(fits_[c], channel_samples(c));
      ch.interpolated = exact_[c];
      report.control_points += ch.control_points;
      report.channels.push_back(ch);
    }
    report.bone_levels.assign(skeleton_.bone_count(), 0);
    for (std::size_t b = 0; b < skeleton_.bone_count(); ++b) {
      const BoneConstants& bone = skeleton_.bone(b);
      for (std::size_t k = 0; k < bone.channel_count; ++k)
        report.bone_levels[b] =
            std::max(report.bone_levels[b], report.channels[bone.channel_offset + k].levels);
    }
    return MultilevelClip(skeleton_, clip_.angle_unit(), clip_.fps(), frames_, std::move(fits_),
                          std::move(report));
  }

  const Skeleton& skeleton_;
  const RawClip& clip_;
  const MultilevelClipSettings& settings_;
  std::size_t frames_, channel_count_, joint_count_;
  std::size_t coarse_ = 4;                    // control points of level 0
  std::vector<std::vector<double>> samples_;  // [channel][frame], angles unwrapped
  std::vector<glm::dvec3> raw_joints_;        // [frame * joint_count + joint]
  std::vector<double> lever_;                 // world length per channel unit
  std::vector<MultilevelBSpline> fits_;
  std::vector<std::vector<double>> current_;  // the fits' values at the frames
  std::vector<bool> exact_;                   // the channel's last level interpolates
  std::vector<LocalPose> local_;
  std::vector<WorldPose> world_;
  std::vector<glm::dvec3> joints_;
  std::vector<double> frame_errors_;
};

}  // namespace

MultilevelClip fit_multilevel_clip(const Skeleton& skeleton, const RawClip& clip,
                                   const MultilevelClipSettings& settings) {
  check_settings(settings);
  check_fit_inputs(skeleton, clip);
  return MultilevelFit(skeleton, clip, settings).run();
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
