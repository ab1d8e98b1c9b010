#pragma once
// Small skeletons and motions built in code, and an independent matrix implementation of the
// handout's FK equations to check the quaternion jobs against.

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/ext/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::test {

inline AsfSkeleton make_skeleton(AngleUnit unit = AngleUnit::degrees,
                                 std::vector<Dof> root_dofs = {Dof::tx, Dof::ty, Dof::tz, Dof::rx,
                                                               Dof::ry, Dof::rz}) {
  AsfSkeleton skeleton;
  skeleton.name = "tiny";
  skeleton.units.angle = unit;
  AsfBone root;
  root.name = "root";
  root.dofs = std::move(root_dofs);
  skeleton.bones.push_back(root);
  return skeleton;
}

inline int add_bone(AsfSkeleton& skeleton, std::string name, int parent, glm::dvec3 direction,
                    double length, glm::dvec3 axis = glm::dvec3(0.0), std::vector<Dof> dofs = {},
                    AxisOrder axis_order = kAxisOrderXYZ) {
  AsfBone bone;
  bone.id = static_cast<int>(skeleton.bones.size());
  bone.name = std::move(name);
  bone.parent = parent;
  bone.direction = direction;
  bone.length = length;
  bone.axis = axis;
  bone.axis_order = axis_order;
  bone.dofs = std::move(dofs);
  skeleton.bones.push_back(std::move(bone));
  return static_cast<int>(skeleton.bones.size()) - 1;
}

// A motion whose frames are given as flat channel vectors in skeleton order.
inline AmcMotion make_motion(const AsfSkeleton& skeleton,
                             const std::vector<std::vector<double>>& frames,
                             AngleUnit unit = AngleUnit::degrees) {
  AmcMotion motion;
  motion.angle = unit;
  for (const AsfBone& bone : skeleton.bones) {
    motion.channel_offset.push_back(motion.channels_per_frame);
    motion.channels_per_frame += bone.dofs.size();
  }
  motion.frame_count = frames.size();
  for (const auto& frame : frames) {
    EXPECT_EQ(frame.size(), motion.channels_per_frame) << "test motion frame has wrong size";
    motion.values.insert(motion.values.end(), frame.begin(), frame.end());
  }
  return motion;
}

// Evaluates one frame of channels to world poses with the jobs under test.
inline std::vector<WorldPose> world_pose(const Skeleton& skeleton, std::span<const double> channels,
                                         AngleUnit unit = AngleUnit::degrees) {
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  EXPECT_TRUE((DofsToLocalJob{&skeleton, channels, unit, local}.Run()));
  EXPECT_TRUE((LocalToWorldJob{&skeleton, local, world}.Run()));
  return world;
}

inline void expect_near(const glm::dvec3& actual, const glm::dvec3& expected, double tolerance,
                        const std::string& what) {
  EXPECT_NEAR(actual.x, expected.x, tolerance) << what << " x";
  EXPECT_NEAR(actual.y, expected.y, tolerance) << what << " y";
  EXPECT_NEAR(actual.z, expected.z, tolerance) << what << " z";
}

// ---- Independent reference: the handout's equations with 4x4 double matrices. ----

inline double radians_of(double value, AngleUnit unit) {
  return unit == AngleUnit::degrees ? value * std::numbers::pi / 180.0 : value;
}

inline glm::dmat4 axis_matrix(char letter, double radians) {
  const glm::dvec3 axis = letter == 'X'   ? glm::dvec3(1, 0, 0)
                          : letter == 'Y' ? glm::dvec3(0, 1, 0)
                                          : glm::dvec3(0, 0, 1);
  return glm::rotate(glm::dmat4(1.0), radians, axis);
}

// Angles applied in `order` (first letter first = rightmost).
inline glm::dmat4 euler_matrix(const glm::dvec3& radians, const AxisOrder& order) {
  glm::dmat4 m(1.0);
  for (const char letter : order) {
    const int axis = letter == 'X' ? 0 : letter == 'Y' ? 1 : 2;
    m = axis_matrix(letter, radians[axis]) * m;
  }
  return m;
}

struct ReferencePose {
  std::vector<glm::dmat4> world;
  std::vector<glm::dvec3> tips;
};

inline ReferencePose reference_fk(const AsfSkeleton& asf, std::span<const double> channels,
                                  AngleUnit unit) {
  const std::size_t count = asf.bones.size();
  ReferencePose pose{std::vector<glm::dmat4>(count), std::vector<glm::dvec3>(count)};
  std::vector<bool> done(count, false);
  std::vector<double> added(count, 0.0);
  std::vector<std::size_t> offsets;
  std::size_t offset = 0;
  for (const AsfBone& bone : asf.bones) {
    offsets.push_back(offset);
    offset += bone.dofs.size();
  }
  const auto d = [&](std::size_t b) {
    return asf.bones[b].direction * (asf.bones[b].length + added[b]);
  };
  // Repeated sweeps: parents may come after children in :bonedata.
  for (std::size_t sweep = 0; sweep < count; ++sweep) {
    for (std::size_t b = 0; b < count; ++b) {
      const AsfBone& bone = asf.bones[b];
      if (done[b] || (bone.parent >= 0 && !done[static_cast<std::size_t>(bone.parent)])) continue;
      glm::dmat4 rotation(1.0);
      glm::dvec3 translation(0.0);
      glm::dvec3 root_angles(0.0);
      for (std::size_t k = 0; k < bone.dofs.size(); ++k) {
        const double value = channels[offsets[b] + k];
        switch (bone.dofs[k]) {
          case Dof::rx:
          case Dof::ry:
          case Dof::rz: {
            const char letter = "XYZ"[static_cast<int>(bone.dofs[k])];
            if (b == 0)
              root_angles[letter - 'X'] += radians_of(value, unit);
            else
              rotation = axis_matrix(letter, radians_of(value, unit)) * rotation;
            break;
          }
          case Dof::tx:
            translation.x += value;
            break;
          case Dof::ty:
            translation.y += value;
            break;
          case Dof::tz:
            translation.z += value;
            break;
          case Dof::l:
            added[b] += value;
            break;
        }
      }
      if (b == 0) {
        const glm::dvec3 orientation(radians_of(asf.root.orientation.x, asf.units.angle),
                                     radians_of(asf.root.orientation.y, asf.units.angle),
                                     radians_of(asf.root.orientation.z, asf.units.angle));
        pose.world[b] = glm::translate(glm::dmat4(1.0), asf.root.position + translation) *
                        euler_matrix(orientation, bone.axis_order) *
                        euler_matrix(root_angles, bone.axis_order);
      } else {
        const glm::dvec3 axis_radians(radians_of(bone.axis.x, asf.units.angle),
                                      radians_of(bone.axis.y, asf.units.angle),
                                      radians_of(bone.axis.z, asf.units.angle));
        const glm::dmat4 l = euler_matrix(axis_radians, bone.axis_order);
        const auto parent = static_cast<std::size_t>(bone.parent);
        pose.world[b] = pose.world[parent] * glm::translate(glm::dmat4(1.0), d(parent)) * l *
                        glm::translate(glm::dmat4(1.0), translation) * rotation * glm::inverse(l);
      }
      pose.tips[b] = glm::dvec3(pose.world[b] * glm::dvec4(d(b), 1.0));
      done[b] = true;
    }
  }
  return pose;
}

}  // namespace mocap::motion::test
