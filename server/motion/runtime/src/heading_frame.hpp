#pragma once
// Splitting the root's world rotation into heading (yaw about world +Y, the up axis of CMU
// data) and a residual swing whose axis is horizontal: q = Ry(heading) * swing.
//
// The twist about Y of q = (w, x, y, z) is (w, 0, y, 0) normalised, so heading = 2 atan2(y, w)
// and swing = Ry(-heading) * q = (n, w x/n - y z/n, 0, w z/n + y x/n) with n = |(w, y)|: its
// y component is exactly 0 and its w >= 0, so (swing.x, swing.z) describe it completely.
// Degenerate only for a body turned upside down (w = y = 0), far from any gait.

#include <cmath>

#include <glm/ext/quaternion_double.hpp>

namespace mocap::motion::detail {

struct HeadingSplit {
  double heading = 0.0;  // radians, in (-2pi, 2pi]: unwrap across frames with a 2pi turn
  double swing_x = 0.0;
  double swing_z = 0.0;
};

inline HeadingSplit split_heading(const glm::dquat& q) noexcept {
  const double n = std::sqrt(q.w * q.w + q.y * q.y);
  if (n < 1e-12) return {0.0, q.x, q.z};
  const double c = q.w / n;
  const double s = q.y / n;
  return {2.0 * std::atan2(q.y, q.w), c * q.x - s * q.z, c * q.z + s * q.x};
}

// Inverse of split_heading; the swing is renormalised so fitted components stay a rotation.
inline glm::dquat join_heading(double heading, double swing_x, double swing_z) noexcept {
  const double sq = swing_x * swing_x + swing_z * swing_z;
  glm::dquat swing(1.0, 0.0, 0.0, 0.0);
  if (sq < 1.0) {
    swing = glm::dquat(std::sqrt(1.0 - sq), swing_x, 0.0, swing_z);
  } else {
    const double inv = 1.0 / std::sqrt(sq);
    swing = glm::dquat(0.0, swing_x * inv, 0.0, swing_z * inv);
  }
  const glm::dquat yaw(std::cos(0.5 * heading), 0.0, std::sin(0.5 * heading), 0.0);
  return yaw * swing;
}

// d/dt of join_heading(heading, swing_x, swing_z), given each argument's rate.
inline glm::dquat join_heading_rate(double heading, double heading_rate, double swing_x,
                                    double swing_x_rate, double swing_z,
                                    double swing_z_rate) noexcept {
  const double sq = swing_x * swing_x + swing_z * swing_z;
  const double sq_rate_half = swing_x * swing_x_rate + swing_z * swing_z_rate;
  glm::dquat swing(1.0, 0.0, 0.0, 0.0);
  glm::dquat swing_rate(0.0, 0.0, 0.0, 0.0);
  if (sq < 1.0) {
    const double w = std::sqrt(1.0 - sq);
    swing = glm::dquat(w, swing_x, 0.0, swing_z);
    swing_rate = glm::dquat(-sq_rate_half / w, swing_x_rate, 0.0, swing_z_rate);
  } else {
    // d(v / |v|) = (v' - v (v . v') / |v|^2) / |v|
    const double inv = 1.0 / std::sqrt(sq);
    const double radial = sq_rate_half * inv * inv;
    swing = glm::dquat(0.0, swing_x * inv, 0.0, swing_z * inv);
    swing_rate = glm::dquat(0.0, (swing_x_rate - swing_x * radial) * inv, 0.0,
                            (swing_z_rate - swing_z * radial) * inv);
  }
  const double c = std::cos(0.5 * heading);
  const double s = std::sin(0.5 * heading);
  const glm::dquat yaw(c, 0.0, s, 0.0);
  const glm::dquat yaw_rate(-0.5 * heading_rate * s, 0.0, 0.5 * heading_rate * c, 0.0);
  return yaw_rate * swing + yaw * swing_rate;
}

}  // namespace mocap::motion::detail
