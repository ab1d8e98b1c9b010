#include "sine_trajectory.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace mocap::rig::tools {

SineTrajectory::SineTrajectory(const RigConfig& config, double amplitude_fraction,
                               double frequency_hz)
    : config_(config), frequency_hz_(frequency_hz) {
  if (!(amplitude_fraction >= 0.0 && amplitude_fraction <= 1.0))
    throw std::invalid_argument("sine trajectory: amplitude fraction must be in [0, 1]");
  if (!(frequency_hz > 0.0)) throw std::invalid_argument("sine trajectory: frequency must be > 0");
  for (const ActuatorConfig& actuator : config.actuators) {
    const double half_range = 0.5 * (actuator.max_position - actuator.min_position);
    axes_.push_back({actuator.min_position + half_range, amplitude_fraction * half_range});
  }
}

std::vector<double> SineTrajectory::positions(double t) const {
  std::vector<double> result;
  for (const SineAxis& axis : axes_)
    result.push_back(axis.center +
                     axis.amplitude * std::sin(2.0 * std::numbers::pi * frequency_hz_ * t));
  return result;
}

std::vector<double> SineTrajectory::source_values(double t) const {
  std::vector<double> result(axes_.size());
  source_values(t, result);
  return result;
}

void SineTrajectory::source_values(double t, std::span<double> out) const {
  const double phase = std::sin(2.0 * std::numbers::pi * frequency_hz_ * t);
  for (std::size_t i = 0; i < axes_.size() && i < out.size(); ++i) {
    const ActuatorConfig& actuator = config_.actuators[i];
    // The envelope maps source s to offset + sign * scale * s.
    const double sign = actuator.invert ? -1.0 : 1.0;
    out[i] =
        (axes_[i].center + axes_[i].amplitude * phase - actuator.offset) / (sign * actuator.scale);
  }
}

}  // namespace mocap::rig::tools
