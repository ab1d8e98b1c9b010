#pragma once
// A small skeleton with everything BVH must express beyond rotations: a placed and oriented
// root, bone axes, translation and length dofs on inner and leaf bones, names with spaces; and
// a motion that moves every channel.

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion::test {

inline AsfBone test_bone(std::string name, int parent, glm::dvec3 direction, double length,
                         glm::dvec3 axis, std::vector<Dof> dofs) {
  AsfBone bone;
  bone.name = std::move(name);
  bone.parent = parent;
  bone.direction = direction;
  bone.length = length;
  bone.axis = axis;
  bone.dofs = std::move(dofs);
  return bone;
}

// root -> spine -> "left  arm" (l) -> "left hand" (tx, l: a leaf whose length varies)
//               -> "right arm" (l) -> "right hand" (constant l)
// root -> leg
inline AsfSkeleton dof_rich_skeleton() {
  using enum Dof;
  AsfSkeleton asf;
  asf.name = "dof rich";
  asf.root.position = {1.0, 2.0, 3.0};
  asf.root.orientation = {10.0, 20.0, 30.0};
  AsfBone root =
      test_bone("root", -1, glm::dvec3(0.0), 0.0, glm::dvec3(0.0), {tx, ty, tz, rx, ry, rz});
  asf.bones = {
      root,
      test_bone("spine", 0, {0.0, 1.0, 0.0}, 5.0, {0.0, 0.0, 30.0}, {rx, ry, rz}),
      test_bone("left  arm", 1, {1.0, 0.0, 0.0}, 3.0, {10.0, 0.0, 0.0}, {rz, ry, rx, l}),
      test_bone("left hand", 2, {1.0, 0.0, 0.0}, 1.0, {0.0, 20.0, 0.0}, {rx, tx, l}),
      test_bone("right arm", 1, {-1.0, 0.0, 0.0}, 3.0, {0.0, 0.0, 0.0}, {ry, l}),
      test_bone("right hand", 4, {-1.0, 0.0, 0.0}, 1.0, {0.0, 0.0, 0.0}, {l}),
      test_bone("leg", 0, {0.0, -1.0, 0.0}, 4.0, {0.0, 0.0, 0.0}, {rx}),
  };
  for (std::size_t b = 0; b < asf.bones.size(); ++b) asf.bones[b].id = static_cast<int>(b);
  return asf;
}

// Every channel moves (angles by tens of degrees, translations and lengths by fractions of a
// unit, the root travels), except the `l` of "right hand", held at 0.5.
inline AmcMotion wavy_motion(const AsfSkeleton& asf, std::size_t frames) {
  AmcMotion motion;
  motion.frame_count = frames;
  for (const AsfBone& bone : asf.bones) {
    motion.channel_offset.push_back(motion.channels_per_frame);
    motion.channels_per_frame += bone.dofs.size();
  }
  for (std::size_t b = 0; b < asf.bones.size(); ++b)
    motion.file_bone_order.push_back(static_cast<int>(b));
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t b = 0; b < asf.bones.size(); ++b) {
      for (std::size_t k = 0; k < asf.bones[b].dofs.size(); ++k) {
        const double phase = 0.11 * static_cast<double>(f) + 1.3 * static_cast<double>(b * 3 + k);
        const Dof dof = asf.bones[b].dofs[k];
        double value = 0.0;
        if (is_angle(dof)) {
          value = 70.0 * std::sin(phase);
        } else if (dof == Dof::l) {
          value = asf.bones[b].name == "right hand" ? 0.5 : 0.3 + 0.2 * std::sin(phase);
        } else {
          value = 0.4 * std::sin(phase) + (b == 0 ? 0.2 * static_cast<double>(f) : 0.0);
        }
        motion.values.push_back(value);
      }
    }
  }
  return motion;
}

}  // namespace mocap::motion::test
