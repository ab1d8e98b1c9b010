#include "mocap/motion/skeleton.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>

#include <glm/ext/quaternion_common.hpp>
#include <glm/geometric.hpp>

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

bool is_bounded(const glm::dvec3& v) {
  return std::abs(v.x) <= kMaxMagnitude && std::abs(v.y) <= kMaxMagnitude &&
         std::abs(v.z) <= kMaxMagnitude;
}

const std::string kBeyondMagnitude = " beyond +-" +
                                     std::to_string(static_cast<long long>(kMaxMagnitude)) +
                                     ", the largest magnitude accepted";

void check_bone_numbers(const AsfSkeleton& asf, std::size_t index) {
  const AsfBone& bone = asf.bones[index];
  if (!is_finite(bone.direction)) fail(asf, describe_bone(asf, index) + ": non-finite direction");
  if (!is_bounded(bone.direction))
    fail(asf, describe_bone(asf, index) + ": a direction component is" + kBeyondMagnitude);
  if (!std::isfinite(bone.length) || bone.length < 0.0)
    fail(asf, describe_bone(asf, index) + ": length must be finite and >= 0, got " +
                  std::to_string(bone.length));
  if (bone.length > kMaxMagnitude)
    fail(asf, describe_bone(asf, index) + ": length is" + kBeyondMagnitude);
  if (index != 0 && !(glm::length(bone.direction * bone.length) <= kMaxMagnitude))
    fail(asf,
         describe_bone(asf, index) + ": the offset (direction x length) is" + kBeyondMagnitude);
  if (!is_finite(bone.axis)) fail(asf, describe_bone(asf, index) + ": non-finite axis angles");
  if (!is_valid_axis_order(bone.axis_order))
    fail(asf, describe_bone(asf, index) + ": axis order \"" +
                  std::string(bone.axis_order.begin(), bone.axis_order.end()) +
                  "\" is not a permutation of XYZ");
  if (!bone.limits.empty() && bone.limits.size() != bone.dofs.size())
    fail(asf, describe_bone(asf, index) + ": " + std::to_string(bone.limits.size()) +
                  " limit pairs for " + std::to_string(bone.dofs.size()) + " dofs");
  for (std::size_t k = 0; k < bone.limits.size(); ++k)
    if (!(bone.limits[k].min <= bone.limits[k].max))  // also false for NaN
      fail(asf, describe_bone(asf, index) + ": limit pair " + std::to_string(k) +
                    " has min > max or NaN");
}

// At the rest pose every bone frame has the root's orientation, so a tip lies within the root
// position's distance plus the offsets along its chain of the origin.
void check_rest_pose_reach(const AsfSkeleton& asf, std::span<const int> order) {
  std::vector<double> reach(asf.bones.size(), 0.0);
  for (const int index : order) {
    const auto b = static_cast<std::size_t>(index);
    const AsfBone& bone = asf.bones[b];
    reach[b] = b == 0 ? glm::length(asf.root.position)
                      : reach[static_cast<std::size_t>(bone.parent)] +
                            glm::length(bone.direction * bone.length);
    if (!(reach[b] <= kMaxMagnitude))
      fail(asf, describe_bone(asf, b) + ": the rest-pose tip may lie" + kBeyondMagnitude +
                    " from the origin");
  }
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
  std::unordered_map<std::string_view, std::size_t> first_use;
  first_use.reserve(asf.bones.size());
  for (std::size_t b = 0; b < asf.bones.size(); ++b) {
    const auto [at, inserted] = first_use.emplace(asf.bones[b].name, b);
    if (!inserted)
      fail(asf, "bone name '" + asf.bones[b].name + "' is used by indices " +
                    std::to_string(at->second) + " and " + std::to_string(b));
  }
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
  if (!is_bounded(asf.root.position)) fail(asf, "a root position component is" + kBeyondMagnitude);
  evaluation_order_ = topological_order(asf);
  check_rest_pose_reach(asf, evaluation_order_);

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
