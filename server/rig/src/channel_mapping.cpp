#include "mocap/rig/channel_mapping.hpp"

#include <stdexcept>
#include <unordered_map>

namespace mocap::rig {

ChannelMapping::ChannelMapping(const RigConfig& config, std::span<const std::string> channel_layout)
    : channel_count_(channel_layout.size()) {
  std::unordered_map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < channel_layout.size(); ++i) index_of.emplace(channel_layout[i], i);
  for (const ActuatorConfig& actuator : config.actuators) {
    std::vector<Term> terms;
    for (const SourceTerm& term : actuator.source) {
      auto found = index_of.find(term.channel);
      if (found == index_of.end())
        throw std::invalid_argument("actuator '" + actuator.name + "': source channel '" +
                                    term.channel + "' is not in the pose's channel layout");
      terms.push_back({found->second, term.weight});
    }
    terms_.push_back(std::move(terms));
  }
}

void ChannelMapping::combine(std::span<const double> channel_values,
                             std::span<double> source_values) const {
  if (channel_values.size() != channel_count_)
    throw std::invalid_argument("pose has " + std::to_string(channel_values.size()) +
                                " channel values, the layout has " +
                                std::to_string(channel_count_));
  if (source_values.size() != terms_.size())
    throw std::invalid_argument("need one source slot per actuator");
  for (std::size_t a = 0; a < terms_.size(); ++a) {
    double sum = 0.0;
    for (const Term& term : terms_[a]) sum += term.weight * channel_values[term.channel];
    source_values[a] = sum;
  }
}

std::vector<double> ChannelMapping::combine(std::span<const double> channel_values) const {
  std::vector<double> out(terms_.size());
  combine(channel_values, out);
  return out;
}

double source_to_actuator(const ActuatorConfig& actuator, double source_value) {
  const double sign = actuator.invert ? -1.0 : 1.0;
  return actuator.offset + sign * actuator.scale * source_value;
}

}  // namespace mocap::rig
