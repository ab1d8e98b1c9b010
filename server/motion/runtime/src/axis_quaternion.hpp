#pragma once
// Small helpers shared by the fitted-clip samplers (fitted_clip.cpp, fitted_world.cpp).

#include <glm/ext/quaternion_double.hpp>

#include "fast_sincos.hpp"
#include "mocap/motion/acclaim.hpp"

namespace mocap::motion::detail {

// (cos, sin * e_axis) * q without the zero products.
inline glm::dquat rotate_about_axis(int axis, SinCos sc, const glm::dquat& q) noexcept {
  const double c = sc.cos;
  const double s = sc.sin;
  switch (axis) {
    case 0:
      return {c * q.w - s * q.x, c * q.x + s * q.w, c * q.y - s * q.z, c * q.z + s * q.y};
    case 1:
      return {c * q.w - s * q.y, c * q.x + s * q.z, c * q.y + s * q.w, c * q.z - s * q.x};
    default:
      return {c * q.w - s * q.z, c * q.x - s * q.y, c * q.y + s * q.x, c * q.z + s * q.w};
  }
}

inline int dof_axis(Dof dof) noexcept {
  switch (dof) {
    case Dof::rx:
    case Dof::tx:
      return 0;
    case Dof::ry:
    case Dof::ty:
      return 1;
    default:
      return 2;
  }
}

}  // namespace mocap::motion::detail
