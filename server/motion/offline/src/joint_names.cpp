#include "mocap/motion/joint_names.hpp"

#include <string>
#include <unordered_set>

namespace mocap::motion {

namespace {

bool is_ros_name_byte(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// `base`, or base + "_2", "_3", ...: the first that `taken` lacks; recorded in `taken`.
std::string first_free(const std::string& base, std::unordered_set<std::string>& taken) {
  std::string name = base;
  for (int suffix = 2; taken.contains(name); ++suffix) name = base + "_" + std::to_string(suffix);
  taken.insert(name);
  return name;
}

}  // namespace

std::string ros_name(std::string_view name) {
  std::string out;
  out.reserve(name.size() + 1);
  if (name.empty() || (name.front() >= '0' && name.front() <= '9')) out += '_';
  for (const char c : name) out += is_ros_name_byte(c) ? c : '_';
  return out;
}

std::vector<std::string> ros_bone_names(const AsfSkeleton& skeleton) {
  std::unordered_set<std::string> taken;
  std::vector<std::string> names;
  names.reserve(skeleton.bones.size());
  for (const AsfBone& bone : skeleton.bones)
    names.push_back(first_free(ros_name(bone.name), taken));
  return names;
}

std::vector<RosJoint> ros_joints(const AsfSkeleton& skeleton) {
  const std::vector<std::string> bone_names = ros_bone_names(skeleton);
  std::vector<RosJoint> joints;
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b) {
    std::unordered_set<std::string> taken;  // a dof listed twice in this bone
    const std::vector<Dof>& dofs = skeleton.bones[b].dofs;
    for (std::size_t k = 0; k < dofs.size(); ++k) {
      if (dofs[k] == Dof::l) continue;
      const std::string name = first_free(bone_names[b] + "_" + dof_name(dofs[k]), taken);
      joints.push_back(RosJoint{static_cast<int>(b), k, dofs[k], name});
    }
  }
  return joints;
}

}  // namespace mocap::motion
