#pragma once
// A synthetic pose stream for driving a rig without motion data: every actuator follows a
// sine around the middle of its range. Produces source values (what ChannelMapping would
// output), so the safety envelope's own scale/offset/invert mapping is exercised.

#include <span>
#include <vector>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::tools {

struct SineAxis {
  double center = 0.0;     // actuator units
  double amplitude = 0.0;  // actuator units
};

class SineTrajectory {
 public:
  // `amplitude_fraction` of each actuator's half range; `frequency_hz` for all.
  SineTrajectory(const RigConfig& config, double amplitude_fraction, double frequency_hz);

  // Actuator positions at time t (seconds).
  std::vector<double> positions(double t) const;
  // The same, mapped back through scale/offset/invert to source values.
  std::vector<double> source_values(double t) const;
  // The same into `out` (one value per actuator), without allocating.
  void source_values(double t, std::span<double> out) const;

  const std::vector<SineAxis>& axes() const { return axes_; }
  double frequency_hz() const { return frequency_hz_; }

 private:
  const RigConfig& config_;
  std::vector<SineAxis> axes_;
  double frequency_hz_;
};

}  // namespace mocap::rig::tools
