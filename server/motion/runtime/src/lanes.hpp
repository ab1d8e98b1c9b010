#pragma once
// Four doubles as one value (GCC/Clang vector extension) for the evaluation hot loops: a
// quaternion (x, y, z, w as GLM stores it), a vector with a spare lane, or one quantity of four
// bones. The x86-64-v3 clones run each operation as one AVX2 instruction, the baseline as two
// SSE2 ones. Same formulas as GLM's scalar code, so results differ at most in the last bits
// (fused multiply-adds), as between the clones already.
//
// Rule: every function that takes or returns Lanes4 is always inlined (so no lambdas taking
// them). A real call would pass them in AVX registers from an x86-64-v3 clone but in memory
// from baseline code, and the two would disagree (a sanitizer build, which inlines less,
// showed it). So the ABI that GCC's -Wpsabi warns about never applies (CMakeLists.txt).

#include <cstring>

#include <glm/gtc/quaternion.hpp>

namespace mocap::motion::detail {

using Lanes4 = double __attribute__((vector_size(32)));
using LaneMask4 = long long __attribute__((vector_size(32)));

#define MOCAP_LANES_INLINE [[gnu::always_inline]] inline

MOCAP_LANES_INLINE Lanes4 load4(const double* from) noexcept {
  Lanes4 lanes;
  std::memcpy(&lanes, from, sizeof lanes);
  return lanes;
}

MOCAP_LANES_INLINE void store4(double* to, Lanes4 lanes) noexcept {
  std::memcpy(to, &lanes, sizeof lanes);
}

// Element by element: a 24-byte memcpy into a vector goes through the stack and stalls the
// next load of it.
MOCAP_LANES_INLINE Lanes4 load3(const double* from) noexcept {  // spare lane 0
  return Lanes4{from[0], from[1], from[2], 0.0};
}

MOCAP_LANES_INLINE void store3(double* to, Lanes4 lanes) noexcept {
  to[0] = lanes[0];
  to[1] = lanes[1];
  to[2] = lanes[2];
}

MOCAP_LANES_INLINE Lanes4 broadcast(double value) noexcept {
  return Lanes4{value, value, value, value};
}

template <int Lane>
MOCAP_LANES_INLINE Lanes4 splat(Lanes4 lanes) noexcept {  // every lane = lanes[Lane]
  return __builtin_shufflevector(lanes, lanes, Lane, Lane, Lane, Lane);
}

MOCAP_LANES_INLINE Lanes4 quat_lanes(const glm::dquat& q) noexcept { return load4(&q.x); }
MOCAP_LANES_INLINE void store_quat(glm::dquat& q, Lanes4 lanes) noexcept { store4(&q.x, lanes); }

// p * q, Hamilton product; lanes x, y, z, w.
MOCAP_LANES_INLINE Lanes4 quat_multiply(Lanes4 p, Lanes4 q) noexcept {
  const Lanes4 q_for_x = __builtin_shufflevector(q, q, 3, 2, 1, 0) * Lanes4{1.0, -1.0, 1.0, -1.0};
  const Lanes4 q_for_y = __builtin_shufflevector(q, q, 2, 3, 0, 1) * Lanes4{1.0, 1.0, -1.0, -1.0};
  const Lanes4 q_for_z = __builtin_shufflevector(q, q, 1, 0, 3, 2) * Lanes4{-1.0, 1.0, 1.0, -1.0};
  // Two independent multiply-adds then one add: half the latency of one chain of four.
  return (broadcast(p[3]) * q + broadcast(p[0]) * q_for_x) +
         (broadcast(p[1]) * q_for_y + broadcast(p[2]) * q_for_z);
}

// a x b in lanes x, y, z (the spare lane is garbage).
MOCAP_LANES_INLINE Lanes4 cross3(Lanes4 a, Lanes4 b) noexcept {
  return __builtin_shufflevector(a, a, 1, 2, 0, 3) * __builtin_shufflevector(b, b, 2, 0, 1, 3) -
         __builtin_shufflevector(a, a, 2, 0, 1, 3) * __builtin_shufflevector(b, b, 1, 2, 0, 3);
}

// Unit quaternion q applied to v (lanes x, y, z): v + w t + u x t with t = 2 u x v, u = q.xyz,
// the same steps as GLM's quat * vec3.
MOCAP_LANES_INLINE Lanes4 rotate(Lanes4 q, Lanes4 v) noexcept {
  const Lanes4 uv = cross3(q, v);
  const Lanes4 uuv = cross3(q, uv);
  return v + (uv * broadcast(q[3]) + uuv) * 2.0;
}

#undef MOCAP_LANES_INLINE

}  // namespace mocap::motion::detail
