// `mocap urdf SKEL.asf|SKEL.bvh [--out FILE] [--units m|asf]`: the skeleton as a URDF robot for
// ROS (robot_state_publisher, RViz). Link and joint layout, names and units: docs/urdf.md.
//
// For bone b with parent p, FK is M(p->b) = T(d_p) L T(t) R(dofs) L^-1 (docs/conventions.md).
// The URDF chain from link p is: fixed joint `<b>_axis` (T(d_p) L) to link `<b>_axis`; one
// prismatic joint per translation dof; one revolute (or continuous) joint per rotation dof, the
// last listed dof nearest the parent, so that the first listed is applied first; fixed joint
// `<b>_frame` (L^-1) to link `<b>`, the bone frame; fixed joint `<b>_tip` (T(d_b)) to link
// `<b>_tip`. Each moving joint's child is a massless link `<joint>_link`.

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <mocap/xmltext/xml_text.hpp>

#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/joint_names.hpp"
#include "mocap/motion/skeleton.hpp"
#include "output_file.hpp"

namespace mocap::cli {

namespace {

struct UrdfOptions {
  std::string skeleton_path;
  std::string out_path;  // empty: stdout
  std::string units = "m";
};

// One ASF length unit is 1/length inch (`:units length`).
constexpr double kMetresPerInch = 0.0254;
// Visual only: a bone's cylinder radius as a fraction of its length.
constexpr double kRadiusPerLength = 0.1;

struct Rpy {
  double roll = 0.0, pitch = 0.0, yaw = 0.0;  // URDF: R = Rz(yaw) Ry(pitch) Rx(roll)
};

// Entry (row, column) of a GLM matrix, which is stored column by column.
double at(const glm::dmat3& m, int row, int column) { return m[column][row]; }

glm::dmat3 rotation_about(char axis, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  glm::dmat3 m(1.0);
  const int k = axis - 'X';  // the axis turns the plane of the next two, cyclically
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  m[i][i] = c;
  m[j][j] = c;
  m[i][j] = s;  // column i, row j
  m[j][i] = -s;
  return m;
}

// The URDF roll, pitch, yaw of a rotation matrix; at gimbal lock (pitch = ±90°) yaw is 0.
Rpy rpy_of(const glm::dmat3& m) {
  const double cos_pitch = std::hypot(at(m, 0, 0), at(m, 1, 0));
  Rpy rpy;
  rpy.pitch = std::atan2(-at(m, 2, 0), cos_pitch);
  if (cos_pitch > 1e-12) {
    rpy.roll = std::atan2(at(m, 2, 1), at(m, 2, 2));
    rpy.yaw = std::atan2(at(m, 1, 0), at(m, 0, 0));
  } else {
    rpy.roll = std::atan2(-at(m, 1, 2), at(m, 1, 1));
  }
  return rpy;
}

// L of a bone's `axis` line, composed in its axis order (application order).
glm::dmat3 axis_frame(const motion::AsfBone& bone, motion::AngleUnit unit) {
  glm::dmat3 frame(1.0);
  for (const char axis : bone.axis_order) {
    const double angle = bone.axis[axis - 'X'];
    frame = rotation_about(axis, motion::to_radians(angle, unit)) * frame;
  }
  return frame;
}

// L as roll, pitch, yaw: for the usual XYZ order the axis angles themselves (L = Rz Ry Rx).
Rpy axis_rpy(const motion::AsfBone& bone, motion::AngleUnit unit) {
  if (bone.axis_order == motion::kAxisOrderXYZ)
    return {motion::to_radians(bone.axis.x, unit), motion::to_radians(bone.axis.y, unit),
            motion::to_radians(bone.axis.z, unit)};
  return rpy_of(axis_frame(bone, unit));
}

std::string triple(double x, double y, double z) {
  // + 0.0 writes -0 as 0.
  return format_double(x + 0.0) + " " + format_double(y + 0.0) + " " + format_double(z + 0.0);
}
std::string triple(const glm::dvec3& v) { return triple(v.x, v.y, v.z); }
std::string triple(const Rpy& r) { return triple(r.roll, r.pitch, r.yaw); }

struct JointLimit {
  double lower = 0.0, upper = 0.0;
};

struct UrdfJoint {
  std::string name;
  std::string type;  // fixed, revolute, continuous, prismatic
  std::string parent, child;
  glm::dvec3 xyz{0.0};
  Rpy rpy;
  std::optional<glm::dvec3> axis;
  std::optional<JointLimit> limit;
};

// The URDF text, refusing a second link or joint of one name (bone names that collide with
// another bone's derived names, e.g. a bone "a_tip" beside a bone "a").
class UrdfText {
 public:
  // `source` names the skeleton file in errors.
  UrdfText(std::string source, const std::string& robot, const std::string& units)
      : source_(std::move(source)) {
    out_ = "<?xml version=\"1.0\"?>\n<!-- Written by `mocap urdf` (docs/urdf.md). Lengths in " +
           units + ", angles in radians. -->\n<robot name=\"" + xmltext::xml_escape(robot) +
           "\">\n";
  }

  void comment(const std::string& text) { out_ += "  <!-- " + text + " -->\n"; }

  void link(const std::string& name, const std::string& visual = "") {
    claim(link_names_, name, "links");
    out_ += "  <link name=\"" + xmltext::xml_escape(name) + "\"";
    out_ += visual.empty() ? "/>\n" : ">\n" + visual + "  </link>\n";
  }

  void joint(const UrdfJoint& joint) {
    claim(joint_names_, joint.name, "joints");
    out_ +=
        "  <joint name=\"" + xmltext::xml_escape(joint.name) + "\" type=\"" + joint.type + "\">\n";
    out_ += "    <parent link=\"" + xmltext::xml_escape(joint.parent) + "\"/>\n";
    out_ += "    <child link=\"" + xmltext::xml_escape(joint.child) + "\"/>\n";
    out_ += "    <origin xyz=\"" + triple(joint.xyz) + "\" rpy=\"" + triple(joint.rpy) + "\"/>\n";
    if (joint.axis) out_ += "    <axis xyz=\"" + triple(*joint.axis) + "\"/>\n";
    // A motion capture skeleton has no actuators; urdfdom requires effort and velocity.
    if (joint.limit)
      out_ += "    <limit lower=\"" + format_double(joint.limit->lower) + "\" upper=\"" +
              format_double(joint.limit->upper) + "\" effort=\"0\" velocity=\"0\"/>\n";
    out_ += "  </joint>\n";
  }

  std::string finish() { return out_ + "</robot>\n"; }

 private:
  void claim(std::unordered_set<std::string>& names, const std::string& name, const char* what) {
    if (!names.insert(name).second)
      throw UsageError(source_ + ": the URDF would have two " + what + " named '" + name +
                       "' (a bone's name equals a name derived from another bone, docs/urdf.md)");
  }

  std::string source_;
  std::string out_;
  std::unordered_set<std::string> link_names_, joint_names_;
};

// A cylinder from the link's origin to `offset` (the bone, in metres or ASF units); none for a
// bone of length 0.
std::string bone_visual(const glm::dvec3& offset) {
  const double length = glm::length(offset);
  if (!(length > 0.0)) return "";
  const glm::dvec3 along = offset / length;
  // Rz(yaw) Ry(pitch) takes the cylinder's z axis onto the bone.
  const Rpy rpy{0.0, std::atan2(std::hypot(along.x, along.y), along.z),
                std::atan2(along.y, along.x)};
  return "    <visual>\n      <origin xyz=\"" + triple(offset * 0.5) + "\" rpy=\"" + triple(rpy) +
         "\"/>\n      <geometry><cylinder radius=\"" + format_double(length * kRadiusPerLength) +
         "\" length=\"" + format_double(length) + "\"/></geometry>\n    </visual>\n";
}

glm::dvec3 unit_axis(motion::Dof dof) {
  switch (dof) {
    case motion::Dof::rx:
    case motion::Dof::tx:
      return {1.0, 0.0, 0.0};
    case motion::Dof::ry:
    case motion::Dof::ty:
      return {0.0, 1.0, 0.0};
    default:
      return {0.0, 0.0, 1.0};
  }
}

// The moving joint of one dof: limits in radians or output length units; a rotation without two
// finite limits is continuous; a translation without them gets ±kMaxMagnitude.
UrdfJoint dof_joint(const motion::AsfSkeleton& asf, const motion::RosJoint& ros, double scale) {
  const motion::AsfBone& bone = asf.bones[static_cast<std::size_t>(ros.bone)];
  const bool rotation = motion::is_angle(ros.dof);
  UrdfJoint joint;
  joint.name = ros.name;
  joint.axis = unit_axis(ros.dof);
  std::optional<motion::DofLimit> limit;
  if (!bone.limits.empty()) limit = bone.limits[ros.dof_index];
  const bool finite = limit && std::isfinite(limit->min) && std::isfinite(limit->max);
  if (rotation) {
    joint.type = finite ? "revolute" : "continuous";
    if (finite)
      joint.limit = JointLimit{motion::to_radians(limit->min, asf.units.angle),
                               motion::to_radians(limit->max, asf.units.angle)};
  } else {
    joint.type = "prismatic";
    joint.limit = finite
                      ? JointLimit{limit->min * scale, limit->max * scale}
                      : JointLimit{-motion::kMaxMagnitude * scale, motion::kMaxMagnitude * scale};
  }
  return joint;
}

// The chain from the parent's link to bone b's link and its tip (see the top of this file).
void write_bone(UrdfText& urdf, const motion::AsfSkeleton& asf, std::size_t b,
                const std::vector<std::string>& names, const std::vector<motion::RosJoint>& joints,
                double scale) {
  const motion::AsfBone& bone = asf.bones[b];
  const std::size_t p = static_cast<std::size_t>(bone.parent);
  const motion::AsfBone& parent = asf.bones[p];
  const glm::dvec3 parent_offset =
      p == 0 ? glm::dvec3(0.0) : parent.direction * parent.length * scale;
  const glm::dvec3 offset = bone.direction * bone.length * scale;
  const std::string& name = names[b];

  urdf.comment("bone " + name);
  const std::string axis_link = name + "_axis";
  urdf.link(axis_link);
  urdf.joint({name + "_axis", "fixed", names[p], axis_link, parent_offset,
              axis_rpy(bone, asf.units.angle), std::nullopt, std::nullopt});

  // Translations first (they act in the axis frame, unrotated by R), then the rotations, the
  // last listed nearest the parent.
  std::vector<const motion::RosJoint*> chain;
  for (const motion::RosJoint& joint : joints)
    if (static_cast<std::size_t>(joint.bone) == b && !motion::is_angle(joint.dof))
      chain.push_back(&joint);
  for (auto it = joints.rbegin(); it != joints.rend(); ++it)
    if (static_cast<std::size_t>(it->bone) == b && motion::is_angle(it->dof)) chain.push_back(&*it);

  std::string previous = axis_link;
  for (const motion::RosJoint* ros : chain) {
    UrdfJoint joint = dof_joint(asf, *ros, scale);
    joint.parent = previous;
    joint.child = ros->name + "_link";
    urdf.link(joint.child);
    urdf.joint(joint);
    previous = joint.child;
  }

  urdf.link(name, bone_visual(offset));
  urdf.joint({name + "_frame", "fixed", previous, name, glm::dvec3(0.0),
              rpy_of(glm::transpose(axis_frame(bone, asf.units.angle))), std::nullopt,
              std::nullopt});
  urdf.link(name + "_tip");
  urdf.joint(
      {name + "_tip", "fixed", name, name + "_tip", offset, Rpy{}, std::nullopt, std::nullopt});
}

void warn_about_length_dofs(const motion::AsfSkeleton& asf, const std::string& source) {
  for (std::size_t b = 1; b < asf.bones.size(); ++b)
    for (const motion::Dof dof : asf.bones[b].dofs)
      if (dof == motion::Dof::l) {
        std::cerr << "mocap: warning: " << source << ": bone '" << asf.bones[b].name
                  << "' has an `l` (length) dof, which URDF cannot express: the URDF keeps its "
                     "rest length\n";
        break;
      }
}

std::string urdf_text(const LoadedSkeleton& loaded, double scale, const std::string& units) {
  const motion::AsfSkeleton& asf = loaded.asf;
  const std::vector<std::string> names = motion::ros_bone_names(asf);
  const std::vector<motion::RosJoint> joints = motion::ros_joints(asf);
  const std::string robot =
      asf.name.empty() ? motion::ros_name(std::filesystem::path(loaded.source).stem().string())
                       : motion::ros_name(asf.name);

  UrdfText urdf(loaded.source, robot, units);
  urdf.comment("The root link " + names[0] +
               " carries the root's translation and rotation (position, orientation and its "
               "tx ty tz rx ry rz dofs): TF gives its pose, e.g. a world -> " +
               names[0] + " transform.");
  urdf.link(names[0]);
  for (std::size_t b = 1; b < asf.bones.size(); ++b) write_bone(urdf, asf, b, names, joints, scale);
  return urdf.finish();
}

int run_urdf(const UrdfOptions& options) {
  const LoadedSkeleton loaded = load_skeleton(options.skeleton_path);
  const double scale = options.units == "m" ? kMetresPerInch / loaded.asf.units.length : 1.0;
  if (!std::isfinite(scale) || !(scale > 0.0))
    throw UsageError(options.skeleton_path + ": `:units length` must be positive to convert to m");
  warn_about_length_dofs(loaded.asf, loaded.source);
  const std::string text =
      urdf_text(loaded, scale, options.units == "m" ? "metres" : "the skeleton's length units");
  if (options.out_path.empty())
    std::cout << text;
  else
    write_file(options.out_path, [&](std::ostream& out) { out << text; });
  return kExitOk;
}

}  // namespace

Command add_urdf_command(CLI::App& parent) {
  auto options = std::make_shared<UrdfOptions>();
  CLI::App* app = parent.add_subcommand(
      "urdf", "Write the skeleton as a URDF robot for ROS: a link per bone, a joint per dof");
  app->add_option("skeleton", options->skeleton_path, "ASF skeleton file, or a BVH file")
      ->required();
  app->add_option("--out", options->out_path, "Write the URDF to this file (default: stdout)");
  app->add_option("--units", options->units,
                  "Length unit of the URDF: m = metres (1 ASF unit = 0.0254 / `:units length` m), "
                  "asf = the skeleton's own length units")
      ->check(CLI::IsMember({"m", "asf"}))
      ->capture_default_str();
  return {app, [options] { return run_urdf(*options); }};
}

}  // namespace mocap::cli
