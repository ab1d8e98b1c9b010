#pragma once
// Joint channels (plain doubles named like "lfemur.rx") -> one source value per actuator (a
// linear combination of channels), and source value -> actuator units (scale/offset/invert).

#include <span>
#include <string>
#include <vector>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig {

class ChannelMapping {
 public:
  // Resolves every actuator's source channels against the channel layout of the incoming
  // poses. Throws std::invalid_argument naming the actuator and channel that is missing.
  ChannelMapping(const RigConfig& config, std::span<const std::string> channel_layout);

  std::size_t channel_count() const { return channel_count_; }
  std::size_t actuator_count() const { return terms_.size(); }

  // One source value per actuator. Non-finite channel values propagate (the envelope rejects
  // them). Throws std::invalid_argument when the pose does not match the channel layout.
  void combine(std::span<const double> channel_values, std::span<double> source_values) const;
  std::vector<double> combine(std::span<const double> channel_values) const;

 private:
  struct Term {
    std::size_t channel;
    double weight;
  };
  std::size_t channel_count_ = 0;
  std::vector<std::vector<Term>> terms_;
};

// offset + (invert ? -1 : 1) · scale · source, in the actuator's units.
double source_to_actuator(const ActuatorConfig& actuator, double source_value);

}  // namespace mocap::rig
