#pragma once
// Plain data read from Acclaim ASF/AMC files, in the files' own units.
//
// Values are kept exactly as written (angles in the file's angle unit, lengths in ASF length
// units) so that parse -> write -> parse reproduces identical data. Conversion to radians and
// the precomputed transforms live in the runtime Skeleton (skeleton.hpp).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace mocap::motion {

enum class AngleUnit : std::uint8_t { degrees, radians };

// One animated channel of a bone. `l` scales the bone's length (added to `length`).
enum class Dof : std::uint8_t { rx, ry, rz, tx, ty, tz, l };

// rx, ry, rz: values in the skeleton's angle unit, which wrap at a full turn.
constexpr bool is_angle(Dof dof) noexcept {
  return dof == Dof::rx || dof == Dof::ry || dof == Dof::rz;
}

// "rx", "tx", ... as written in ASF files (lower case).
const char* dof_name(Dof dof) noexcept;
std::optional<Dof> dof_from_name(std::string_view name) noexcept;  // case-insensitive

// Rotation order of an `axis` line: letters in application order. "XYZ" means rotate about
// X first, then Y, then Z, i.e. the matrix Rz * Ry * Rx.
using AxisOrder = std::array<char, 3>;
inline constexpr AxisOrder kAxisOrderXYZ{'X', 'Y', 'Z'};

struct DofLimit {
  double min = 0.0;  // may be -inf when written as "-inf"
  double max = 0.0;
};

struct Units {
  double mass = 1.0;
  double length = 1.0;  // CMU: 0.45, i.e. one unit is 1/0.45 inch
  AngleUnit angle = AngleUnit::degrees;
};

// Bone 0 of AsfSkeleton::bones is always the root. Its dofs come from the root's `order`
// line, its axis from `:root axis`, and direction/length are zero.
struct AsfBone {
  int id = 0;                 // `id` line; 0 for the root
  std::string name;           // "root" for bone 0
  glm::dvec3 direction{0.0};  // unit-ish vector in the world frame at zero pose
  double length = 0.0;        // ASF length units
  glm::dvec3 axis{0.0};       // X, Y, Z angles of the `axis` line, file angle unit
  AxisOrder axis_order = kAxisOrderXYZ;
  std::vector<Dof> dofs;         // AMC value order
  std::vector<DofLimit> limits;  // empty, or one per dof
  int parent = -1;               // index into AsfSkeleton::bones; -1 for the root
};

struct AsfRoot {
  glm::dvec3 position{0.0};     // `position` line
  glm::dvec3 orientation{0.0};  // `orientation` line, file angle unit, applied in axis_order
};

struct AsfSkeleton {
  std::string version;  // `:version`, e.g. "1.10"
  std::string name;     // `:name`
  Units units;
  std::string documentation;  // `:documentation` text, lines joined with '\n'
  AsfRoot root;
  std::vector<AsfBone> bones;  // [0] = root, then :bonedata order

  // Index of a bone by name, or -1.
  int find_bone(std::string_view bone_name) const noexcept;
  // Children of each bone in :hierarchy order (derived from `parent`).
  std::vector<std::vector<int>> children() const;
};

// Frame-major channel values read from an AMC file, normalised to skeleton order:
// frame f, bone b, dof k is values[f * channels_per_frame + channel_offset[b] + k].
struct AmcMotion {
  std::string header_comment;  // first comment line(s), without the leading '#'
  bool fully_specified = true;
  AngleUnit angle = AngleUnit::degrees;
  bool force_all_joints_3dof = false;  // file had :FORCE-ALL-JOINTS-BE-3DOF (3 values per bone)
  int first_frame_label = 1;           // label of the first frame as written
  std::size_t frame_count = 0;
  std::size_t channels_per_frame = 0;       // sum of dof counts over all bones
  std::vector<std::size_t> channel_offset;  // per skeleton bone (root first)
  std::vector<int> file_bone_order;         // bone indices in the order the first frame listed them
                                            // (bones it lacked, read as zero, are appended)
  std::vector<double> values;

  std::span<const double> frame(std::size_t f) const {
    return {values.data() + f * channels_per_frame, channels_per_frame};
  }
};

}  // namespace mocap::motion
