#pragma once
// BioVision Hierarchy (BVH) reader. A BVH file is read into the same AsfSkeleton + AmcMotion
// that the ASF/AMC readers produce, so a BVH clip is fitted, looped, retargeted, served and
// driven onto a rig exactly like an ASF/AMC one. docs/conventions.md ("BVH") gives the mapping.
//
// The mapping in short:
// - One bone per ROOT/JOINT, named as in the file. The root joint is bone 0.
// - A joint with exactly one child (a JOINT or an End Site) is a bone from the joint to that
//   child: direction x length = the child's OFFSET. A joint with no child, or with two or more,
//   has length 0; each of its JOINT children with a non-zero OFFSET then hangs from a link bone
//   "<joint>:<child>" (no dofs, direction x length = that OFFSET). The root always has length 0
//   (an ASF root has no length), so each root child with a non-zero OFFSET gets a link bone too.
//   An End Site that cannot be its joint's tip (on the root, or beside JOINT children) likewise
//   ends a link bone "<joint>:End Site" when its OFFSET is non-zero. Zero-length bones have
//   direction (0, 0, 0); others a unit direction and length = |OFFSET|.
// - Bone order: the joints in file order, each link bone just before the joint it leads to (an
//   End Site's link bone just after its joint), so parents precede children.
// - Rotation channels compose in file order, first channel outermost: `Zrotation Yrotation
//   Xrotation` is R = Rz Ry Rx. A bone's `dof` list is in application order, so its rotation
//   dofs are the channels reversed (rx ry rz), after its position dofs (file order). The root
//   keeps the file order of its channels and gets axis_order = the rotation channels reversed
//   instead (axes it lacks appended), so its rotation channels may not repeat an axis; no
//   joint may list a channel twice.
// - Bone 0 keeps the BVH root's name (write_asf wants "root": rename it before writing an ASF).
// - Position channels give the joint's translation from its parent directly (as Blender and
//   most tools read them); OFFSET is the rest pose. The motion stores `value - OFFSET` in the
//   tx/ty/tz dofs (on the root, `position` = the root's OFFSET).
// - Angles are degrees. Lengths are the file's units (units.length = options.length_unit).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/asf.hpp"

namespace mocap::motion {

enum class BvhChannel : std::uint8_t {
  x_position,
  y_position,
  z_position,
  x_rotation,
  y_rotation,
  z_rotation
};

struct BvhReadOptions {
  AsfReadOptions limits{};   // as for an ASF: bones (link bones included), names, depth
  double length_unit = 1.0;  // recorded as AsfSkeleton::units.length (ASF meaning)
};

// One ROOT/JOINT as written.
struct BvhJoint {
  std::string name;
  int parent = -1;  // index into BvhMotion::joints; -1 for the root
  glm::dvec3 offset{0.0};
  std::vector<BvhChannel> channels;    // file order
  std::optional<glm::dvec3> end_site;  // its End Site's OFFSET, if it has one
  int bone = 0;                        // index into BvhMotion::skeleton.bones
  int end_site_bone = -1;              // the bone whose tip is the End Site (-1: none)
  int line = 0;                        // where the joint is declared (1-based)
};

struct BvhMotion {
  AsfSkeleton skeleton;
  AmcMotion motion;              // skeleton channel order (see above), degrees
  double frame_time = 0.0;       // seconds, as written in `Frame Time:`
  std::vector<BvhJoint> joints;  // file order; joints[0] is the root
  double fps() const { return 1.0 / frame_time; }
};

// Parses BVH text. Throws ParseError naming file:line:column and what was expected: a missing
// HIERARCHY or MOTION section, unknown channel names, a channel count that disagrees with the
// names, colliding joint names, a Frames count that disagrees with the frame lines, a frame
// with the wrong number of values, non-finite values or values beyond kMaxMagnitude
// (skeleton.hpp), a Frame Time that is not a positive finite number, and what
// options.limits refuses. skeleton.name is the file name's stem (empty if it cannot be an ASF
// :name); frames are labelled from 1.
BvhMotion parse_bvh(std::string_view text, std::string_view file_name = "<memory>",
                    const BvhReadOptions& options = {});
// Reads the file with read_whole_file (regular files only, never blocks on a FIFO).
BvhMotion read_bvh_file(const std::filesystem::path& path, const BvhReadOptions& options = {});

// True when the path ends in ".bvh" (any case): how callers tell a BVH source from an ASF.
bool is_bvh_path(const std::filesystem::path& path);

}  // namespace mocap::motion
