#pragma once
// BioVision Hierarchy (BVH) writer: local poses of a skeleton, frame by frame, as BVH text that
// Blender's importer and parse_bvh (bvh.hpp) read back to the same world joint positions.
//
// The layout (docs/export.md):
// - ROOT = bone 0, OFFSET = the root's `position`, channels `Xposition Yposition Zposition
//   Zrotation Yrotation Xrotation`: the root's local translation (position + tx, ty, tz) and
//   rotation.
// - One JOINT per other bone, depth first, children in bone order. OFFSET = the parent's d
//   (direction x length), i.e. the rest pose; channels `Zrotation Yrotation Xrotation` (the local
//   rotation L R L^-1; every bone frame is world-aligned at rest, as BVH's are). A joint whose
//   local translation is ever not its OFFSET (translation dofs, or `l` dofs on its parent) also
//   gets `Xposition Yposition Zposition` first, holding the translation from its parent.
// - A leaf bone ends in an End Site at its tip (d, plus its `l` dofs when they are constant).
//   A leaf whose `l` dofs vary gets one more joint "<bone>.tip" with only position channels.
// - Euler angles in degrees, R = Rz Ry Rx (first channel outermost). Each frame picks, of the
//   two decompositions of a rotation, the one nearer the previous frame's angles after adding
//   whole turns, so the curves are continuous; at gimbal lock (Y at +-90) X keeps the previous
//   frame's value and Z takes the rest.
// - Names are written as they are (BVH names are the rest of the line); numbers in shortest
//   round-trip form.

#include <optional>
#include <span>
#include <string>

#include <glm/ext/quaternion_double.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

// Frames of local poses (LocalPose: rotation, translation from the parent, added length), as
// ClipSampler's local_rotations kind or DofsToLocalJob produce them: frame-major,
// skeleton.bone_count() poses per frame, at `frame_time` seconds apart.
//
// Throws std::invalid_argument (naming the bone or frame) for no frames, a pose count that is
// not a whole number of frames, a frame_time that is not finite and > 0, non-finite poses, and
// bone names BVH cannot hold: empty, with a line break, or starting or ending in whitespace.
std::string write_bvh(const Skeleton& skeleton, std::span<const LocalPose> poses,
                      double frame_time);

// Euler angles in degrees (x, y, z) with rotation = Rz(z) Ry(y) Rx(x). Without `previous`: y in
// [-90, 90], x and z in [-180, 180]. With it: of the two decompositions, the one nearest
// `previous` once each angle is moved by whole turns towards it; at gimbal lock x = previous.x.
glm::dvec3 zyx_euler_degrees(const glm::dquat& rotation,
                             const std::optional<glm::dvec3>& previous = std::nullopt);

}  // namespace mocap::motion
