#pragma once
// Bit-exact comparisons for the fuzzers: whatever parses must survive write -> parse.

#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "mocap/motion/acclaim.hpp"

namespace mocap::fuzz {

// Stops the run (libFuzzer records the input) with a note on what differed.
[[noreturn]] inline void round_trip_failure(const char* what) {
  std::fprintf(stderr, "round-trip mismatch: %s\n", what);
  std::abort();
}

inline bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

inline bool same_bits(const glm::dvec3& a, const glm::dvec3& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z);
}

inline void check_same(const motion::AsfSkeleton& a, const motion::AsfSkeleton& b) {
  if (a.version != b.version || a.name != b.name || a.documentation != b.documentation) {
    round_trip_failure("header text");
  }
  if (!same_bits(a.units.mass, b.units.mass) || !same_bits(a.units.length, b.units.length) ||
      a.units.angle != b.units.angle) {
    round_trip_failure("units");
  }
  if (!same_bits(a.root.position, b.root.position) ||
      !same_bits(a.root.orientation, b.root.orientation)) {
    round_trip_failure("root");
  }
  if (a.bones.size() != b.bones.size()) round_trip_failure("bone count");
  for (std::size_t i = 0; i < a.bones.size(); ++i) {
    const motion::AsfBone& x = a.bones[i];
    const motion::AsfBone& y = b.bones[i];
    if (x.id != y.id || x.name != y.name || x.parent != y.parent || x.dofs != y.dofs ||
        x.axis_order != y.axis_order || !same_bits(x.direction, y.direction) ||
        !same_bits(x.length, y.length) || !same_bits(x.axis, y.axis) ||
        x.limits.size() != y.limits.size()) {
      round_trip_failure("bone");
    }
    for (std::size_t k = 0; k < x.limits.size(); ++k) {
      if (!same_bits(x.limits[k].min, y.limits[k].min) ||
          !same_bits(x.limits[k].max, y.limits[k].max)) {
        round_trip_failure("limits");
      }
    }
  }
}

inline void check_same(const motion::AmcMotion& a, const motion::AmcMotion& b) {
  if (a.header_comment != b.header_comment || a.fully_specified != b.fully_specified ||
      a.angle != b.angle || a.force_all_joints_3dof != b.force_all_joints_3dof ||
      a.first_frame_label != b.first_frame_label || a.frame_count != b.frame_count ||
      a.channels_per_frame != b.channels_per_frame || a.channel_offset != b.channel_offset ||
      a.file_bone_order != b.file_bone_order || a.values.size() != b.values.size()) {
    round_trip_failure("motion layout");
  }
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    if (!same_bits(a.values[i], b.values[i])) round_trip_failure("motion values");
  }
}

}  // namespace mocap::fuzz
