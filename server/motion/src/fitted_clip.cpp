#include "mocap/motion/fitted_clip.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "channel_pose.hpp"

namespace mocap::motion {

FittedClip::FittedClip(Skeleton skeleton, AngleUnit angle_unit, double fps, std::size_t frame_count,
                       std::vector<CubicBSpline> channels, FitReport report)
    : skeleton_(std::move(skeleton)),
      angle_unit_(angle_unit),
      fps_(fps),
      frame_count_(frame_count),
      channels_(std::move(channels)),
      report_(std::move(report)) {
  if (!std::isfinite(fps_) || fps_ <= 0.0)
    throw std::invalid_argument("FittedClip: fps must be finite and > 0, got " +
                                std::to_string(fps_));
  if (frame_count_ < 2)
    throw std::invalid_argument("FittedClip: needs at least 2 frames, got " +
                                std::to_string(frame_count_));
  if (channels_.size() != skeleton_.channel_count())
    throw std::invalid_argument("FittedClip: " + std::to_string(channels_.size()) +
                                " channel splines for a skeleton with " +
                                std::to_string(skeleton_.channel_count()) + " channels");
}

bool FittedSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->bone_count();
}

bool FittedSampleJob::Run() const {
  if (!Validate()) return false;
  const std::span<const CubicBSpline> channels = clip->channels();
  detail::local_poses_from_channels(
      clip->skeleton(), clip->angle_unit(),
      [&](std::size_t channel) { return channels[channel].value(time); }, output,
      /*skip_root=*/false);
  return true;
}

bool FittedDofSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->channel_count();
}

bool FittedDofSampleJob::Run() const {
  if (!Validate()) return false;
  const std::span<const CubicBSpline> channels = clip->channels();
  for (std::size_t c = 0; c < channels.size(); ++c) output[c] = channels[c].value(time);
  return true;
}

}  // namespace mocap::motion
