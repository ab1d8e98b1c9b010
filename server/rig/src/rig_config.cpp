#include "mocap/rig/rig_config.hpp"

#include <stdexcept>

namespace mocap::rig {

std::string to_string(Protocol protocol) {
  switch (protocol) {
    case Protocol::odrive:
      return "odrive";
    case Protocol::mit:
      return "mit";
    case Protocol::cia402:
      return "cia402";
    case Protocol::hid:
      return "hid";
    case Protocol::maestro:
      return "maestro";
    case Protocol::sim:
      return "sim";
  }
  return "?";
}

std::string to_string(Units units) {
  switch (units) {
    case Units::deg:
      return "deg";
    case Units::rad:
      return "rad";
    case Units::turns:
      return "turns";
    case Units::us:
      return "us";
    case Units::counts:
      return "counts";
  }
  return "?";
}

std::string to_string(WatchdogAction action) {
  return action == WatchdogAction::hold ? "hold" : "home";
}

std::string to_string(TransportKind kind) {
  switch (kind) {
    case TransportKind::socketcan:
      return "socketcan";
    case TransportKind::hid:
      return "hid";
    case TransportKind::usb:
      return "usb";
    case TransportKind::sim:
      return "sim";
  }
  return "?";
}

const TransportConfig& RigConfig::transport_of(const ActuatorConfig& actuator) const {
  auto found = transports.find(actuator.transport);
  if (found == transports.end())
    throw std::out_of_range("actuator '" + actuator.name + "' names unknown transport '" +
                            actuator.transport + "'");
  return found->second;
}

const MitModel& RigConfig::mit_model_of(const ActuatorConfig& actuator) const {
  auto found = mit_models.find(actuator.mit_model);
  if (found == mit_models.end())
    throw std::out_of_range("actuator '" + actuator.name + "' names unknown MIT model '" +
                            actuator.mit_model + "'");
  return found->second;
}

}  // namespace mocap::rig
