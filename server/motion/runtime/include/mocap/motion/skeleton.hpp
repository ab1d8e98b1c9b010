#pragma once
// Runtime skeleton: an immutable, evaluation-ready form of an AsfSkeleton.
//
// Built once; every per-bone constant of the forward-kinematics equations (docs/conventions.md)
// is precomputed in double precision and radians, so the pose jobs (pose.hpp) only combine
// them with channel values. Bone indices are those of AsfSkeleton::bones (0 = root).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/ext/quaternion_double.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

// Largest magnitude accepted for the numbers that place points: direction components, bone
// lengths, the root position, AMC channel values, a bone's offset (|direction x length|) and
// the distance of a rest-pose bone tip from the origin. Far beyond any capture (CMU values stay
// below 1e3), and small enough that nothing computed from such values can overflow: sums along
// a chain of 65535 bones with `l` dofs, squares in the spline fits, finite differences and the
// float copies of the fast fitted form all stay finite.
inline constexpr double kMaxMagnitude = 1e9;

// Precomputed constants of one bone. For bone b with parent p:
//   M(p -> b) = T(parent_offset) * axis * T(translation dofs) * R(rotation dofs) * axis_inverse
// and the bone's tip is its world frame applied to `offset`.
struct BoneConstants {
  glm::dquat axis{1.0, 0.0, 0.0, 0.0};          // L: the bone's `axis` line as a rotation
  glm::dquat axis_inverse{1.0, 0.0, 0.0, 0.0};  // L^-1
  glm::dvec3 direction{0.0};                    // as in the ASF (world frame at zero pose)
  double length = 0.0;                          // ASF length units
  glm::dvec3 offset{0.0};                       // d = direction * length (root: 0)
  glm::dvec3 parent_offset{0.0};                // d of the parent (root and its children: 0)
  int parent = -1;                              // -1 for the root
  std::size_t channel_offset = 0;               // first channel of this bone in a frame
  std::size_t channel_count = 0;                // number of dofs
};

// Root placement from the ASF's :root section, in radians.
struct RootConstants {
  glm::dvec3 position{0.0};                    // added to the tx, ty, tz channels
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // `orientation`, composed in axis_order
  AxisOrder axis_order = kAxisOrderXYZ;        // also orders the rx, ry, rz channels
};

class Skeleton {
 public:
  // Throws std::invalid_argument naming the bone and the problem when the skeleton is not
  // usable: no root, bad parent links or cycles, bones unreachable from the root, axis orders
  // that are not a permutation of XYZ, non-finite numbers, negative lengths, limits with NaN
  // or min > max, numbers, offsets or rest-pose tips beyond kMaxMagnitude.
  explicit Skeleton(const AsfSkeleton& asf);
  static Skeleton build(const AsfSkeleton& asf) { return Skeleton(asf); }

  std::size_t bone_count() const noexcept { return bones_.size(); }
  const BoneConstants& bone(std::size_t index) const { return bones_.at(index); }
  std::span<const BoneConstants> bones() const noexcept { return bones_; }
  const RootConstants& root() const noexcept { return root_; }
  const std::string& bone_name(std::size_t index) const { return names_.at(index); }
  int find_bone(std::string_view name) const noexcept;  // -1 when absent

  // Parents before children; starts with the root. Needed because :bonedata order need not be
  // topological.
  std::span<const int> evaluation_order() const noexcept { return evaluation_order_; }

  // Channel layout of one frame, identical to AmcMotion::channel_offset / channels_per_frame:
  // bones in skeleton order, each bone's dofs in its `dof` (root: `order`) line order.
  std::size_t channel_count() const noexcept { return channel_dofs_.size(); }
  std::span<const std::size_t> channel_offsets() const noexcept { return channel_offsets_; }
  std::span<const Dof> channel_dofs() const noexcept { return channel_dofs_; }  // per channel
  std::span<const Dof> bone_dofs(std::size_t index) const;

 private:
  std::vector<BoneConstants> bones_;
  std::vector<std::string> names_;
  RootConstants root_;
  std::vector<int> evaluation_order_;
  std::vector<std::size_t> channel_offsets_;
  std::vector<Dof> channel_dofs_;
};

// One bone's length change for scale_bone_lengths.
struct BoneLengthScale {
  std::string bone;     // bone name as in the ASF
  double factor = 1.0;  // new length = factor * old length; must be finite and >= 0
};

// A copy of `skeleton` with the named bones' lengths multiplied by their factors (e.g. legs to
// 60 %). Directions, axes and dofs are unchanged, so joint angles mean the same thing. Throws
// std::invalid_argument for an unknown bone, the root, or a bad factor.
AsfSkeleton scale_bone_lengths(const AsfSkeleton& skeleton,
                               std::span<const BoneLengthScale> scales);

}  // namespace mocap::motion
