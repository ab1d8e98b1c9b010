#include "mocap/motion/acclaim.hpp"

#include "ascii.hpp"

namespace mocap::motion {

namespace {
constexpr const char* kDofNames[] = {"rx", "ry", "rz", "tx", "ty", "tz", "l"};
}  // namespace

const char* dof_name(Dof dof) noexcept {
  const auto index = static_cast<std::size_t>(dof);
  return index < std::size(kDofNames) ? kDofNames[index] : "?";
}

std::optional<Dof> dof_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < std::size(kDofNames); ++i) {
    if (detail::iequals(name, kDofNames[i])) return static_cast<Dof>(i);
  }
  return std::nullopt;
}

int AsfSkeleton::find_bone(std::string_view bone_name) const noexcept {
  for (std::size_t i = 0; i < bones.size(); ++i) {
    if (bones[i].name == bone_name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<std::vector<int>> AsfSkeleton::children() const {
  std::vector<std::vector<int>> result(bones.size());
  for (std::size_t i = 0; i < bones.size(); ++i) {
    const int parent = bones[i].parent;
    if (parent >= 0 && static_cast<std::size_t>(parent) < bones.size()) {
      result[static_cast<std::size_t>(parent)].push_back(static_cast<int>(i));
    }
  }
  return result;
}

}  // namespace mocap::motion
