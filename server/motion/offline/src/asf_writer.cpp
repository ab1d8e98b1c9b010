// ASF writer: CMU layout, shortest round-trip numbers, hierarchy in depth-first order.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/motion/asf.hpp"
#include "text_scanner.hpp"

namespace mocap::motion {

namespace {

using detail::append_double;

void append_vector(std::string& out, const glm::dvec3& v) {
  append_double(out, v.x);
  out += ' ';
  append_double(out, v.y);
  out += ' ';
  append_double(out, v.z);
}

void append_axis_order(std::string& out, const AxisOrder& order) {
  out.append(order.data(), order.size());
}

bool is_writable_name(std::string_view name) {
  if (name.empty() || name.front() == '#' || name.front() == ':' || name == "begin" ||
      name == "end") {
    return false;
  }
  for (const char c : name) {
    if (detail::is_blank(c) || c == '\n') return false;
  }
  return true;
}

bool is_single_line(std::string_view text) { return text.find('\n') == std::string_view::npos; }

// Throws std::invalid_argument for a skeleton that no ASF file could describe.
void validate(const AsfSkeleton& skeleton) {
  const auto bad = [](const std::string& what) {
    throw std::invalid_argument("write_asf: " + what);
  };
  if (skeleton.bones.empty() || skeleton.bones[0].name != "root" ||
      skeleton.bones[0].parent != -1) {
    bad("bones[0] must be the root (name \"root\", parent -1)");
  }
  const AsfBone& root = skeleton.bones[0];
  if (root.direction != glm::dvec3(0.0) || root.length != 0.0 || root.axis != glm::dvec3(0.0) ||
      !root.limits.empty()) {
    bad("the root has no direction, length, axis angles or limits in ASF (they must be zero)");
  }
  if (!is_single_line(skeleton.version) || !is_single_line(skeleton.name)) {
    bad(":version and :name must be single lines");
  }
  const auto check_finite = [&](double v, const std::string& what) {
    if (!std::isfinite(v)) bad(what + " is not finite");
  };
  check_finite(skeleton.units.mass, "units.mass");
  check_finite(skeleton.units.length, "units.length");
  for (int i = 0; i < 3; ++i) {
    check_finite(skeleton.root.position[i], "root.position");
    check_finite(skeleton.root.orientation[i], "root.orientation");
  }
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    const AsfBone& bone = skeleton.bones[b];
    const std::string label = "bone " + std::to_string(b) + " ('" + bone.name + "')";
    if (!is_writable_name(bone.name)) bad(label + ": name must be one non-blank token");
    if (b > 0 &&
        (bone.parent < 0 || static_cast<std::size_t>(bone.parent) >= skeleton.bones.size() ||
         static_cast<std::size_t>(bone.parent) == b)) {
      bad(label + ": parent index out of range");
    }
    if (!bone.limits.empty() && bone.limits.size() != bone.dofs.size()) {
      bad(label + ": limits must be empty or one per dof");
    }
    if (b > 0 && !bone.limits.empty() && bone.dofs.empty()) bad(label + ": limits without dofs");
    for (int i = 0; i < 3; ++i) {
      check_finite(bone.direction[i], label + " direction");
      check_finite(bone.axis[i], label + " axis");
    }
    check_finite(bone.length, label + " length");
    for (const DofLimit& limit : bone.limits) {
      if (std::isnan(limit.min) || std::isnan(limit.max)) bad(label + ": NaN limit");
    }
  }
}

// Depth-first hierarchy lines: each parent is root or was already written as a child, which
// is exactly the order parse_asf requires. Throws if some bone is unreachable (a cycle).
void append_hierarchy(std::string& out, const AsfSkeleton& skeleton) {
  const std::vector<std::vector<int>> children = skeleton.children();
  std::vector<int> stack{0};
  std::size_t reached = 1;
  out += ":hierarchy\n  begin\n";
  while (!stack.empty()) {
    const int bone = stack.back();
    stack.pop_back();
    const std::vector<int>& kids = children[static_cast<std::size_t>(bone)];
    if (kids.empty()) continue;
    out += "    ";
    out += skeleton.bones[static_cast<std::size_t>(bone)].name;
    for (const int kid : kids) {
      out += ' ';
      out += skeleton.bones[static_cast<std::size_t>(kid)].name;
    }
    out += '\n';
    reached += kids.size();
    for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back(*it);
  }
  out += "  end\n";
  if (reached != skeleton.bones.size()) {
    throw std::invalid_argument("write_asf: parent links form a cycle (some bones unreachable)");
  }
}

}  // namespace

std::string write_asf(const AsfSkeleton& skeleton) {
  validate(skeleton);
  std::string out;
  out.reserve(256 + skeleton.bones.size() * 256);
  out += "# ASF written by mocapd\n";
  if (!skeleton.version.empty()) out += ":version " + skeleton.version + '\n';
  if (!skeleton.name.empty()) out += ":name " + skeleton.name + '\n';
  out += ":units\n  mass ";
  append_double(out, skeleton.units.mass);
  out += "\n  length ";
  append_double(out, skeleton.units.length);
  out += skeleton.units.angle == AngleUnit::degrees ? "\n  angle deg\n" : "\n  angle rad\n";
  if (!skeleton.documentation.empty()) {
    out += ":documentation\n";
    std::string_view doc = skeleton.documentation;
    while (!doc.empty()) {
      const std::size_t newline = doc.find('\n');
      const std::string_view doc_line = doc.substr(0, newline);
      out += "   ";
      out += doc_line;
      out += '\n';
      doc = newline == std::string_view::npos ? std::string_view{} : doc.substr(newline + 1);
    }
  }

  const AsfBone& root = skeleton.bones[0];
  out += ":root\n   order";
  for (const Dof dof : root.dofs) {
    out += ' ';
    for (const char* c = dof_name(dof); *c; ++c) {
      out += static_cast<char>(*c >= 'a' && *c <= 'z' ? *c - 'a' + 'A' : *c);
    }
  }
  out += "\n   axis ";
  append_axis_order(out, root.axis_order);
  out += "\n   position ";
  append_vector(out, skeleton.root.position);
  out += "\n   orientation ";
  append_vector(out, skeleton.root.orientation);
  out += '\n';

  out += ":bonedata\n";
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b) {
    const AsfBone& bone = skeleton.bones[b];
    out += "  begin\n     id " + std::to_string(bone.id) + "\n     name " + bone.name +
           "\n     direction ";
    append_vector(out, bone.direction);
    out += "\n     length ";
    append_double(out, bone.length);
    out += "\n     axis ";
    append_vector(out, bone.axis);
    out += ' ';
    append_axis_order(out, bone.axis_order);
    out += '\n';
    if (!bone.dofs.empty()) {
      out += "    dof";
      for (const Dof dof : bone.dofs) {
        out += ' ';
        out += dof_name(dof);
      }
      out += '\n';
    }
    for (std::size_t k = 0; k < bone.limits.size(); ++k) {
      out += k == 0 ? "    limits (" : "           (";
      append_double(out, bone.limits[k].min);
      out += ' ';
      append_double(out, bone.limits[k].max);
      out += ")\n";
    }
    out += "  end\n";
  }
  append_hierarchy(out, skeleton);
  return out;
}

AsfSkeleton asf_for_writing(const AsfSkeleton& skeleton) {
  AsfSkeleton asf = skeleton;
  if (asf.bones.empty() || asf.bones[0].name == "root") return asf;
  if (asf.find_bone("root") >= 0)
    throw std::invalid_argument("the root joint '" + asf.bones[0].name +
                                "' becomes the ASF root \"root\", but another bone has that name");
  asf.bones[0].name = "root";
  return asf;
}

}  // namespace mocap::motion
