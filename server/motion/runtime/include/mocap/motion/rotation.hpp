#pragma once
// Quaternion helpers shared by the skeleton, the jobs and the clips.
//
// Conventions (docs/conventions.md): glm::dquat is constructed (w, x, y, z); rotations act on
// column vectors, so q1 * q2 applies q2 first; angles here are radians.

#include <cmath>

#include <glm/ext/quaternion_double.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

// 0, 1, 2 for 'X'/'x', 'Y'/'y', 'Z'/'z'; -1 for anything else.
constexpr int axis_index(char letter) noexcept {
  switch (letter) {
    case 'X':
    case 'x':
      return 0;
    case 'Y':
    case 'y':
      return 1;
    case 'Z':
    case 'z':
      return 2;
    default:
      return -1;
  }
}

// True when `order` names each of X, Y and Z exactly once.
constexpr bool is_valid_axis_order(const AxisOrder& order) noexcept {
  int seen = 0;
  for (const char letter : order) {
    const int axis = axis_index(letter);
    if (axis < 0) return false;
    seen |= 1 << axis;
  }
  return seen == 0b111;
}

// Rotation by `radians` about coordinate axis 0 (X), 1 (Y) or 2 (Z).
inline glm::dquat axis_rotation(int axis, double radians) noexcept {
  const double half = 0.5 * radians;
  const double s = std::sin(half);
  glm::dquat q(std::cos(half), 0.0, 0.0, 0.0);
  q[axis] = s;  // glm::dquat indexes x, y, z, w
  return q;
}

// Rotation by X, Y, Z angles (radians) applied in `order` ("XYZ": X first, i.e. Rz * Ry * Rx).
inline glm::dquat euler_rotation(const glm::dvec3& radians, const AxisOrder& order) noexcept {
  glm::dquat q(1.0, 0.0, 0.0, 0.0);
  for (const char letter : order) {
    const int axis = axis_index(letter);
    q = axis_rotation(axis, radians[axis]) * q;
  }
  return q;
}

// The arc between two unit quaternions, precomputed once so that slerp along it needs no
// inverse trigonometry. theta is the 4D angle between them (half the rotation angle).
struct SlerpArc {
  double theta = 0.0;
  double inv_sin_theta = 0.0;  // 0 when theta is too small to divide by
};

// Angle from the chord lengths: accurate for tiny and for large angles, unlike acos(dot).
inline SlerpArc slerp_arc(const glm::dquat& from, const glm::dquat& to) noexcept {
  const glm::dquat difference = from - to;
  const glm::dquat sum = from + to;
  const double theta =
      2.0 * std::atan2(std::sqrt(glm::dot(difference, difference)), std::sqrt(glm::dot(sum, sum)));
  // Below this the linear blend equals slerp to within theta^2/6, far under double precision.
  constexpr double kLinearBelow = 1e-100;
  return {theta, theta < kLinearBelow ? 0.0 : 1.0 / std::sin(theta)};
}

namespace detail {
// sin(x) for 0 <= x <= 0.5 by its Taylor series up to x^15: the truncation error is below
// 3e-20, so the result is as exact as std::sin while costing a handful of multiply-adds.
// T: double, or four lanes of them (src/lanes.hpp). Always inlined: a function that takes or
// returns four lanes must never be a real call between code built for different CPUs (the
// x86-64-v3 clones pass them in AVX registers, baseline code in memory).
template <typename T>
#if defined(__GNUC__)
[[gnu::always_inline]]
#endif
inline T
sin_small(T x) noexcept {
  const T x2 = x * x;
  T p = T{} - 1.0 / 1307674368000.0;  // -1/15!
  p = p * x2 + 1.0 / 6227020800.0;    // 1/13!
  p = p * x2 - 1.0 / 39916800.0;      // -1/11!
  p = p * x2 + 1.0 / 362880.0;        // 1/9!
  p = p * x2 - 1.0 / 5040.0;          // -1/7!
  p = p * x2 + 1.0 / 120.0;           // 1/5!
  p = p * x2 - 1.0 / 6.0;             // -1/3!
  return x + x * x2 * p;
}
inline constexpr double kSinSmallLimit = 0.5;
}  // namespace detail

// Spherical linear interpolation along a precomputed arc: from at u = 0, to at u = 1. Exact to
// double rounding (no small-angle shortcut); the series only replaces std::sin where it is
// exact, which covers every arc between neighbouring mocap frames in practice.
inline glm::dquat slerp_on_arc(const glm::dquat& from, const glm::dquat& to, const SlerpArc& arc,
                               double u) noexcept {
  double weight_from = 0.0;
  double weight_to = 0.0;
  if (arc.inv_sin_theta == 0.0) {
    weight_from = 1.0 - u;
    weight_to = u;
  } else if (arc.theta <= detail::kSinSmallLimit) {
    weight_from = detail::sin_small((1.0 - u) * arc.theta) * arc.inv_sin_theta;
    weight_to = detail::sin_small(u * arc.theta) * arc.inv_sin_theta;
  } else {
    weight_from = std::sin((1.0 - u) * arc.theta) * arc.inv_sin_theta;
    weight_to = std::sin(u * arc.theta) * arc.inv_sin_theta;
  }
  return glm::dquat(
      weight_from * from.w + weight_to * to.w, weight_from * from.x + weight_to * to.x,
      weight_from * from.y + weight_to * to.y, weight_from * from.z + weight_to * to.z);
}

// Shortest-path slerp between two unit quaternions (flips `to` when they are in opposite
// hemispheres, since q and -q are the same rotation).
inline glm::dquat slerp_shortest(const glm::dquat& from, glm::dquat to, double u) noexcept {
  if (glm::dot(from, to) < 0.0) to = -to;
  return slerp_on_arc(from, to, slerp_arc(from, to), u);
}

}  // namespace mocap::motion
