#include "mocap/motion/loop_clip.hpp"

#include <cmath>
#include <complex>

#include "channel_pose.hpp"
#include "heading_frame.hpp"

namespace mocap::motion {
namespace {

using Complex = std::complex<double>;

}  // namespace

LoopClip::LoopClip(const Skeleton& skeleton, AngleUnit angle_unit)
    : skeleton_(skeleton), angle_unit_(angle_unit) {}

const PeriodicCubicBSpline* LoopClip::channel_curve(std::size_t channel) const noexcept {
  if (channel >= channel_curve_.size() || channel_curve_[channel] < 0) return nullptr;
  return &curves_[static_cast<std::size_t>(channel_curve_[channel])];
}

LoopRootMotion LoopClip::root_motion(double time) const noexcept {
  const double cycles = time / period_;
  LoopRootMotion motion;
  motion.heading = start_heading_ + yaw_per_cycle_ * cycles + curves_[1].value(time);
  motion.rotation =
      detail::join_heading(motion.heading, curves_[2].value(time), curves_[3].value(time));
  const Complex u(curves_[4].value(time), curves_[5].value(time));
  const Complex in_start_heading =
      turning_ ? Complex(centre_re_, centre_im_) + std::polar(1.0, yaw_per_cycle_ * cycles) * u
               : Complex(stride_re_, stride_im_) * cycles + u;
  const Complex w = std::polar(1.0, start_heading_) * in_start_heading;
  motion.position = glm::dvec3(start_position_.x + w.imag(), curves_[0].value(time),
                               start_position_.z + w.real());
  return motion;
}

LoopRootMotion LoopClip::root_rate(double time) const noexcept {
  const double cycles = time / period_;
  const SplineSample height = curves_[0].evaluate(time);
  const SplineSample residual = curves_[1].evaluate(time);
  const SplineSample swing_x = curves_[2].evaluate(time);
  const SplineSample swing_z = curves_[3].evaluate(time);
  const SplineSample u_re = curves_[4].evaluate(time);
  const SplineSample u_im = curves_[5].evaluate(time);
  LoopRootMotion rate;
  const double heading = start_heading_ + yaw_per_cycle_ * cycles + residual.value;
  rate.heading = yaw_per_cycle_ / period_ + residual.first;
  rate.rotation = detail::join_heading_rate(heading, rate.heading, swing_x.value, swing_x.first,
                                            swing_z.value, swing_z.first);
  const Complex u(u_re.value, u_im.value);
  const Complex u_rate(u_re.first, u_im.first);
  const Complex in_start_heading_rate =
      turning_ ? std::polar(1.0, yaw_per_cycle_ * cycles) *
                     (Complex(0.0, yaw_per_cycle_ / period_) * u + u_rate)
               : Complex(stride_re_, stride_im_) / period_ + u_rate;
  const Complex w_rate = std::polar(1.0, start_heading_) * in_start_heading_rate;
  rate.position = glm::dvec3(w_rate.imag(), height.first, w_rate.real());
  return rate;
}

bool LoopSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->bone_count() &&
         (rates.empty() || rates.size() == output.size());
}

bool LoopSampleJob::Run() const {
  if (!Validate()) return false;
  detail::local_poses_from_channels(
      clip->skeleton(), clip->angle_unit(),
      [&](std::size_t channel) {
        const PeriodicCubicBSpline* curve = clip->channel_curve(channel);
        return curve != nullptr ? curve->value(time) : 0.0;
      },
      [&](std::size_t channel) {
        const PeriodicCubicBSpline* curve = clip->channel_curve(channel);
        return curve != nullptr ? curve->evaluate(time).first : 0.0;
      },
      output, rates, /*skip_root=*/true);
  const LoopRootMotion root = clip->root_motion(time);
  output[0].rotation = root.rotation;
  output[0].translation = root.position;
  if (!rates.empty()) {
    const LoopRootMotion rate = clip->root_rate(time);
    rates[0] = {rate.rotation, rate.position, 0.0};
  }
  return true;
}

}  // namespace mocap::motion
