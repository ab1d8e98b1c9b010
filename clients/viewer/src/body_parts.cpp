#include "body_parts.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <string>
#include <string_view>

namespace mocap::viewer {

namespace {

std::string lowercase(const std::string& text) {
  std::string out = text;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The CMU ASF limb bones, each spelled with an l or r in front (lfemur, rtoes...).
constexpr std::array<std::string_view, 12> kCmuLimbStems{
    "hipjoint", "femur",  "tibia", "foot", "toes",    "clavicle",
    "humerus",  "radius", "wrist", "hand", "fingers", "thumb"};

bool is_separator(char c) { return c == '_' || c == '.' || c == '-' || c == ' ' || c == ':'; }

// "l_arm", "L.arm", "arm_l", "arm.L", "mixamorig:LeftArm"...: one letter cut off by a separator.
BodySide side_from_letter(const std::string& name) {
  const std::size_t n = name.size();
  if (n >= 3 && is_separator(name[1])) {
    if (name[0] == 'l') return BodySide::left;
    if (name[0] == 'r') return BodySide::right;
  }
  if (n >= 3 && is_separator(name[n - 2])) {
    if (name[n - 1] == 'l') return BodySide::left;
    if (name[n - 1] == 'r') return BodySide::right;
  }
  return BodySide::centre;
}

}  // namespace

BodySide side_from_name(const std::string& bone_name, bool& named) {
  const std::string name = lowercase(bone_name);
  named = true;
  if (name.find("left") != std::string::npos) return BodySide::left;
  if (name.find("right") != std::string::npos) return BodySide::right;
  if (name.size() > 1 && (name[0] == 'l' || name[0] == 'r')) {
    const std::string_view stem = std::string_view(name).substr(1);
    for (const std::string_view limb : kCmuLimbStems)
      if (stem == limb) return name[0] == 'l' ? BodySide::left : BodySide::right;
  }
  const BodySide letter = side_from_letter(name);
  if (letter != BodySide::centre) return letter;
  // CMU-style BVH exports: LHipJoint, RThumb (a capital L/R before a capital letter).
  if (bone_name.size() > 2 && (bone_name[0] == 'L' || bone_name[0] == 'R') &&
      std::isupper(static_cast<unsigned char>(bone_name[1])) &&
      std::islower(static_cast<unsigned char>(bone_name[2])))
    return bone_name[0] == 'L' ? BodySide::left : BodySide::right;
  named = false;
  return BodySide::centre;
}

std::vector<glm::dvec3> rest_tips(const SkeletonInfo& skeleton) {
  std::vector<glm::dvec3> tips(skeleton.bones.size(), glm::dvec3(0.0));
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    const SkeletonBone& bone = skeleton.bones[b];
    const glm::dvec3 origin = bone.parent >= 0 && static_cast<std::size_t>(bone.parent) < b
                                  ? tips[static_cast<std::size_t>(bone.parent)]
                                  : glm::dvec3(0.0);
    tips[b] = origin + bone.direction * bone.length;
  }
  return tips;
}

std::vector<BodySide> body_sides(const SkeletonInfo& skeleton) {
  const std::vector<glm::dvec3> tips = rest_tips(skeleton);
  double low = 0.0;
  double high = 0.0;
  for (const glm::dvec3& tip : tips) low = std::min(low, tip.y), high = std::max(high, tip.y);
  const double mid_line = 0.04 * std::max(high - low, 1e-9);

  std::vector<BodySide> sides(skeleton.bones.size(), BodySide::centre);
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    const SkeletonBone& bone = skeleton.bones[b];
    bool named = false;
    const BodySide by_name = side_from_name(bone.name, named);
    if (named) {
      sides[b] = by_name;
      continue;
    }
    const bool has_parent = bone.parent >= 0 && static_cast<std::size_t>(bone.parent) < b;
    if (has_parent && sides[static_cast<std::size_t>(bone.parent)] != BodySide::centre) {
      sides[b] = sides[static_cast<std::size_t>(bone.parent)];
      continue;
    }
    if (b == 0) continue;  // the root is the middle by definition
    const glm::dvec3 origin =
        has_parent ? tips[static_cast<std::size_t>(bone.parent)] : glm::dvec3(0.0);
    const double x = 0.5 * (origin.x + tips[b].x);
    if (x > mid_line) sides[b] = BodySide::left;
    if (x < -mid_line) sides[b] = BodySide::right;
  }
  return sides;
}

std::vector<int> foot_point_bones(const SkeletonInfo& skeleton) {
  std::vector<int> out;
  const auto is_foot_name = [](const std::string& name) {
    const std::string lower = lowercase(name);
    for (const char* word : {"foot", "toe", "ankle", "heel"})
      if (lower.find(word) != std::string::npos) return true;
    return false;
  };
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b) {
    if (!is_foot_name(skeleton.bones[b].name)) continue;
    out.push_back(static_cast<int>(b));
    const int parent = skeleton.bones[b].parent;
    if (parent > 0 && !is_foot_name(skeleton.bones[static_cast<std::size_t>(parent)].name))
      out.push_back(parent);  // the shin: its tip is the ankle
  }
  if (out.empty()) {
    const std::vector<glm::dvec3> tips = rest_tips(skeleton);
    std::vector<bool> has_child(skeleton.bones.size(), false);
    for (const SkeletonBone& bone : skeleton.bones)
      if (bone.parent >= 0 && static_cast<std::size_t>(bone.parent) < has_child.size())
        has_child[static_cast<std::size_t>(bone.parent)] = true;
    double low = 0.0;
    double high = 0.0;
    for (const glm::dvec3& tip : tips) low = std::min(low, tip.y), high = std::max(high, tip.y);
    for (std::size_t b = 1; b < skeleton.bones.size(); ++b)
      if (!has_child[b] && tips[b].y < low + 0.1 * (high - low)) out.push_back(static_cast<int>(b));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace mocap::viewer
