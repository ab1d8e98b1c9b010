#pragma once
// Conversions between an actuator's configured units and the units its protocol puts on the
// wire.

#include <numbers>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig {

// Angular units only (deg, rad, turns); 0 for the others.
constexpr double units_per_turn(Units units) {
  switch (units) {
    case Units::deg:
      return 360.0;
    case Units::rad:
      return 2.0 * std::numbers::pi;
    case Units::turns:
      return 1.0;
    default:
      return 0.0;
  }
}

constexpr bool is_angular(Units units) { return units_per_turn(units) != 0.0; }

constexpr double to_turns(double value, Units units) { return value / units_per_turn(units); }
constexpr double to_radians(double value, Units units) {
  return value / units_per_turn(units) * (2.0 * std::numbers::pi);
}
constexpr double from_turns(double turns, Units units) { return turns * units_per_turn(units); }
constexpr double from_radians(double radians, Units units) {
  return radians / (2.0 * std::numbers::pi) * units_per_turn(units);
}

}  // namespace mocap::rig
