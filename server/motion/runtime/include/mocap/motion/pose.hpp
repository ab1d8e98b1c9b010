#pragma once
// Pose evaluation jobs over caller-owned buffers (the ozz-animation job model).
//
// A job is a plain struct: fill in its inputs and output spans, then call Run(). Run() returns
// false without touching the output when Validate() is false, and never allocates, so a caller
// can evaluate poses at a fixed rate with preallocated buffers. Equations: docs/conventions.md.
//
// Every sampling job can also write the exact time derivative of what it writes (a `rates`
// span, empty = not wanted): the chain rule through the same equations, never a finite
// difference. Rates are per second of the time the job samples.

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

// Time derivatives of a LocalPose's fields, per second (same layout, so the same four-lane
// loads apply).
struct LocalPoseRate {
  glm::dquat rotation{0.0, 0.0, 0.0, 0.0};  // d/dt of each component of LocalPose::rotation
  glm::dvec3 translation{0.0};
  double added_length = 0.0;
};

// Time derivatives of a WorldPose's fields, per second, and the bone's angular velocity.
struct WorldPoseRate {
  glm::dquat rotation{0.0, 0.0, 0.0, 0.0};  // d/dt of each component of WorldPose::rotation
  glm::dvec3 origin{0.0};
  glm::dvec3 tip{0.0};
  // World angular velocity (radians per second): rotation' = 0.5 * (0, angular) * rotation.
  glm::dvec3 angular{0.0};
};

// Channel values of one frame (Skeleton::channel_dofs layout, angles in `angle_unit`) -> local
// pose of every bone.
struct DofsToLocalJob {
  const Skeleton* skeleton = nullptr;
  std::span<const double> channels;  // skeleton->channel_count() finite values
  AngleUnit angle_unit = AngleUnit::degrees;
  std::span<LocalPose> output;  // skeleton->bone_count()
  // Optional, both or neither: the channels' time derivatives (angle_unit per second) in, the
  // local poses' time derivatives out.
  std::span<const double> channel_rates{};  // skeleton->channel_count() finite values
  std::span<LocalPoseRate> rates{};         // skeleton->bone_count()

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
  // Optional, both or neither: the local poses' time derivatives in, the world poses' out
  // (WorldPoseRate::tip only when `tips`).
  std::span<const LocalPoseRate> input_rates{};  // skeleton->bone_count()
  std::span<WorldPoseRate> output_rates{};       // skeleton->bone_count()

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
