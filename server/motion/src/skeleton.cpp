#include "mocap/motion/skeleton.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <glm/ext/quaternion_common.hpp>

#include "mocap/motion/angles.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {
namespace {

std::string describe_bone(const AsfSkeleton& asf, std::size_t index) {
  const std::string& name = asf.bones[index].name;
  return "bone '" + (name.empty() ? std::string("<unnamed>") : name) + "' (index " +
         std::to_string(index) + ")";
}

[[noreturn]] void fail(const AsfSkeleton& asf, const std::string& message) {
  throw std::invalid_argument("skeleton '" + asf.name + "': " + message);
}

bool is_finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

void check_bone_numbers(const AsfSkeleton& asf, std::size_t index) {
  const AsfBone& bone = asf.bones[index];
  if (!is_finite(bone.direction)) fail(asf, describe_bone(asf, index) + ": non-finite direction");
  if (!std::isfinite(bone.length) || bone.length < 0.0)
    fail(asf, describe_bone(asf, index) + ": length must be finite and >= 0, got " +
                  std::to_string(bone.length));
  if (!is_finite(bone.axis)) fail(asf, describe_bone(asf, index) + ": non-finite axis angles");
  if (!is_valid_axis_order(bone.axis_order))
    fail(asf, describe_bone(asf, index) + ": axis order \"" +
                  std::string(bone.axis_order.begin(), bone.axis_order.end()) +
                  "\" is not a permutation of XYZ");
}

void check_links(const AsfSkeleton& asf) {
  if (asf.bones.empty()) fail(asf, "no bones (bone 0 must be the root)");
  if (asf.bones[0].parent != -1)
    fail(asf, describe_bone(asf, 0) + ": the root must have no parent");
  const int count = static_cast<int>(asf.bones.size());
  for (int index = 1; index < count; ++index) {
    const int parent = asf.bones[static_cast<std::size_t>(index)].parent;
    if (parent == -1)
      fail(asf, describe_bone(asf, static_cast<std::size_t>(index)) +
                    ": has no parent (missing from :hierarchy)");
    if (parent < 0 || parent >= count || parent == index)
      fail(asf, describe_bone(asf, static_cast<std::size_t>(index)) + ": invalid parent index " +
                    std::to_string(parent));
  }
  for (std::size_t a = 0; a < asf.bones.size(); ++a)
    for (std::size_t b = a + 1; b < asf.bones.size(); ++b)
      if (asf.bones[a].name == asf.bones[b].name)
        fail(asf, "bone name '" + asf.bones[a].name + "' is used by indices " + std::to_string(a) +
                      " and " + std::to_string(b));
}

// Breadth-first from the root, children in index order. Bones caught in a parent cycle are
// never reached, which is how cycles are detected.
std::vector<int> topological_order(const AsfSkeleton& asf) {
  const std::size_t count = asf.bones.size();
  std::vector<std::vector<int>> children(count);
  for (std::size_t index = 1; index < count; ++index)
    children[static_cast<std::size_t>(asf.bones[index].parent)].push_back(static_cast<int>(index));
  std::vector<int> order{0};
  order.reserve(count);
  for (std::size_t next = 0; next < order.size(); ++next)
    for (const int child : children[static_cast<std::size_t>(order[next])]) order.push_back(child);
  if (order.size() != count) {
    std::vector<bool> reached(count, false);
    for (const int index : order) reached[static_cast<std::size_t>(index)] = true;
    for (std::size_t index = 0; index < count; ++index)
      if (!reached[index])
        fail(asf, describe_bone(asf, index) + ": not reachable from the root (parent cycle)");
  }
  return order;
}

glm::dvec3 to_radians(const glm::dvec3& angles, AngleUnit unit) {
  return {to_radians(angles.x, unit), to_radians(angles.y, unit), to_radians(angles.z, unit)};
}

}  // namespace

Skeleton::Skeleton(const AsfSkeleton& asf) {
  check_links(asf);
  for (std::size_t index = 0; index < asf.bones.size(); ++index) check_bone_numbers(asf, index);
  if (!is_finite(asf.root.position) || !is_finite(asf.root.orientation))
    fail(asf, "non-finite root position or orientation");
  evaluation_order_ = topological_order(asf);

  const AngleUnit unit = asf.units.angle;
  root_.position = asf.root.position;
  root_.axis_order = asf.bones[0].axis_order;
  root_.orientation = euler_rotation(to_radians(asf.root.orientation, unit), root_.axis_order);

  bones_.resize(asf.bones.size());
  names_.reserve(asf.bones.size());
  channel_offsets_.reserve(asf.bones.size());
  for (std::size_t index = 0; index < asf.bones.size(); ++index) {
    const AsfBone& source = asf.bones[index];
    BoneConstants& bone = bones_[index];
    bone.parent = source.parent;
    // The root is a point: its frame is placed by the :root section, and it has no extent.
    bone.direction = index == 0 ? glm::dvec3(0.0) : source.direction;
    bone.length = index == 0 ? 0.0 : source.length;
    bone.offset = bone.direction * bone.length;
    // The root's "axis" is only an order: its placement is the :root section.
    if (index != 0) {
      bone.axis = euler_rotation(to_radians(source.axis, unit), source.axis_order);
      bone.axis_inverse = glm::conjugate(bone.axis);
    }
    bone.channel_offset = channel_dofs_.size();
    bone.channel_count = source.dofs.size();
    channel_offsets_.push_back(bone.channel_offset);
    channel_dofs_.insert(channel_dofs_.end(), source.dofs.begin(), source.dofs.end());
    names_.push_back(source.name);
  }
  for (std::size_t index = 1; index < bones_.size(); ++index)
    bones_[index].parent_offset = bones_[static_cast<std::size_t>(bones_[index].parent)].offset;
}

int Skeleton::find_bone(std::string_view name) const noexcept {
  for (std::size_t index = 0; index < names_.size(); ++index)
    if (names_[index] == name) return static_cast<int>(index);
  return -1;
}

std::span<const Dof> Skeleton::bone_dofs(std::size_t index) const {
  const BoneConstants& constants = bones_.at(index);
  return std::span<const Dof>(channel_dofs_)
      .subspan(constants.channel_offset, constants.channel_count);
}

}  // namespace mocap::motion
