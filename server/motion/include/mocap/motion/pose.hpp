#pragma once
// Pose evaluation jobs over caller-owned buffers (the ozz-animation job model).
//
// A job is a plain struct: fill in its inputs and output spans, then call Run(). Run() returns
// false without touching the output when Validate() is false, and never allocates, so a caller
// can evaluate poses at a fixed rate with preallocated buffers. Equations: docs/conventions.md.

#include <span>

#include <glm/ext/quaternion_double.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

// A bone relative to its parent's frame.
struct LocalPose {
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};  // axis * R(rotation dofs) * axis_inverse
  glm::dvec3 translation{0.0};  // origin offset in the parent frame: parent d + axis * (tx,ty,tz)
  double added_length = 0.0;    // the bone's `l` dofs, added to its length (moves its tip)
};

// A bone in the world: its frame (rotation and origin) and the end of the bone.
struct WorldPose {
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
  glm::dvec3 origin{0.0};  // the parent's tip (the root: position + tx, ty, tz)
  glm::dvec3 tip{0.0};     // origin + rotation * direction * (length + added_length)
};

// Channel values of one frame (Skeleton::channel_dofs layout, angles in `angle_unit`) -> local
// pose of every bone.
struct DofsToLocalJob {
  const Skeleton* skeleton = nullptr;
  std::span<const double> channels;  // skeleton->channel_count() finite values
  AngleUnit angle_unit = AngleUnit::degrees;
  std::span<LocalPose> output;  // skeleton->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Local poses -> world frames and tips, parents before children.
struct LocalToWorldJob {
  const Skeleton* skeleton = nullptr;
  std::span<const LocalPose> input;  // skeleton->bone_count()
  std::span<WorldPose> output;       // skeleton->bone_count()
  // false: WorldPose::tip is left as it was. A child's origin comes from its parent's frame, not
  // its tip, so frames alone cost a third less (one rotation of a vector per bone fewer).
  bool tips = true;

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
