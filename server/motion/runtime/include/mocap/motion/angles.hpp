#pragma once
// Angle units and wrap-around arithmetic for Acclaim channel values (degrees or radians).

#include <cmath>
#include <numbers>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

// One full turn in `unit`: 360 for degrees, 2*pi for radians.
constexpr double full_turn(AngleUnit unit) noexcept {
  return unit == AngleUnit::degrees ? 360.0 : 2.0 * std::numbers::pi;
}

constexpr double to_radians(double value, AngleUnit unit) noexcept {
  return unit == AngleUnit::degrees ? value * (std::numbers::pi / 180.0) : value;
}

constexpr double from_radians(double radians, AngleUnit unit) noexcept {
  return unit == AngleUnit::degrees ? radians * (180.0 / std::numbers::pi) : radians;
}

// `to - from` wrapped into [-half turn, +half turn): the shortest way round from `from` to `to`.
inline double shortest_angle_difference(double from, double to, AngleUnit unit) noexcept {
  const double turn = full_turn(unit);
  const double half = 0.5 * turn;
  // std::remainder is exact, so nothing is lost even for values many turns apart.
  double difference = std::remainder(to - from, turn);
  if (difference >= half) difference -= turn;
  return difference;
}

// Interpolates between two angles the shortest way round. The result equals `from` at u = 0 and
// `to` at u = 1 exactly (it is written relative to the nearer end), so sampling between AMC
// frames stays continuous in value at both frames; it is continuous in angle everywhere.
inline double interpolate_angle(double from, double to, double u, AngleUnit unit) noexcept {
  const double difference = shortest_angle_difference(from, to, unit);
  return u < 0.5 ? from + u * difference : to - (1.0 - u) * difference;
}

}  // namespace mocap::motion
