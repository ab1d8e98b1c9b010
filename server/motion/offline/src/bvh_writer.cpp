// BVH writer: hierarchy from the runtime Skeleton, one frame line per pose frame.

#include "mocap/motion/bvh_writer.hpp"

#include <cmath>
#include <numbers>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/ext/quaternion_geometric.hpp>

#include "mocap/motion/rotation.hpp"
#include "text_scanner.hpp"

namespace mocap::motion {

namespace {

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("write_bvh: " + what);
}

// Below this cos(y) the X and Z axes coincide to far under double precision for any bone
// length: X keeps its previous value and Z absorbs the rest (the residual is at most
// 2 pi * this, in radians).
constexpr double kGimbalLockCosine = 1e-10;

struct RotationMatrix {
  double r00, r01, r11, r20, r21, r22;  // the elements the decomposition reads (row, column)
};

RotationMatrix matrix_of(const glm::dquat& q) {
  return {1.0 - 2.0 * (q.y * q.y + q.z * q.z), 2.0 * (q.x * q.y - q.w * q.z),
          1.0 - 2.0 * (q.x * q.x + q.z * q.z), 2.0 * (q.x * q.z - q.w * q.y),
          2.0 * (q.y * q.z + q.w * q.x),       1.0 - 2.0 * (q.x * q.x + q.y * q.y)};
}

// `angle` moved by whole turns to lie within half a turn of `near`.
double unwrap_towards(double angle, double near) {
  return angle + 360.0 * std::round((near - angle) / 360.0);
}

glm::dvec3 unwrap_towards(const glm::dvec3& angles, const glm::dvec3& near) {
  return {unwrap_towards(angles.x, near.x), unwrap_towards(angles.y, near.y),
          unwrap_towards(angles.z, near.z)};
}

double squared_distance(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = a - b;
  return d.x * d.x + d.y * d.y + d.z * d.z;
}

bool is_writable_name(const std::string& name) {
  if (name.empty() || detail::is_blank(name.front()) || detail::is_blank(name.back())) return false;
  return name.find_first_of("\r\n") == std::string::npos;
}

bool is_finite(const LocalPose& pose) {
  return std::isfinite(pose.rotation.w) && std::isfinite(pose.rotation.x) &&
         std::isfinite(pose.rotation.y) && std::isfinite(pose.rotation.z) &&
         std::isfinite(pose.translation.x) && std::isfinite(pose.translation.y) &&
         std::isfinite(pose.translation.z) && std::isfinite(pose.added_length);
}

// One joint of the file, in hierarchy (= frame value) order.
struct Joint {
  int bone = 0;            // the skeleton bone it stands for (a tip joint: its leaf)
  bool tip = false;        // the extra "<bone>.tip" joint of a leaf with varying `l`
  bool positions = false;  // Xposition Yposition Zposition channels (before the rotations)
};

// What the frames need: position channels per bone, the constant tip of each leaf (or none
// when its length varies).
struct FrameAnalysis {
  std::vector<char> moves;          // per bone: local translation ever differs from rest
  std::vector<char> length_varies;  // per bone: added_length not the same in every frame
};

FrameAnalysis analyse(const Skeleton& skeleton, std::span<const LocalPose> poses,
                      std::size_t frames) {
  const std::size_t bones = skeleton.bone_count();
  FrameAnalysis analysis{std::vector<char>(bones, 0), std::vector<char>(bones, 0)};
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t b = 0; b < bones; ++b) {
      const LocalPose& pose = poses[f * bones + b];
      if (!is_finite(pose))
        invalid("frame " + std::to_string(f) + ", bone '" + skeleton.bone_name(b) +
                "': the pose is not finite");
      if (pose.translation != skeleton.bone(b).parent_offset) analysis.moves[b] = 1;
      if (pose.added_length != poses[b].added_length) analysis.length_varies[b] = 1;
    }
  }
  return analysis;
}

class HierarchyWriter {
 public:
  HierarchyWriter(const Skeleton& skeleton, const FrameAnalysis& analysis,
                  std::span<const LocalPose> first_frame)
      : skeleton_(skeleton),
        analysis_(analysis),
        first_frame_(first_frame),
        children_(skeleton.bone_count()) {
    for (std::size_t b = 1; b < skeleton.bone_count(); ++b)
      children_[static_cast<std::size_t>(skeleton.bone(b).parent)].push_back(static_cast<int>(b));
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
      if (!is_writable_name(skeleton.bone_name(b)))
        invalid("bone " + std::to_string(b) + " name '" + skeleton.bone_name(b) +
                "' cannot be written (BVH names are the rest of a line: not empty, no line "
                "break, no whitespace at either end)");
      used_names_.insert(skeleton.bone_name(b));
    }
  }

  // Writes the HIERARCHY section; the joints in the order their frame values go.
  std::vector<Joint> write(std::string& out) {
    out += "HIERARCHY\n";
    // Depth first without recursion (a chain may be as deep as the skeleton is large): a
    // negative entry closes the joint ~entry.
    std::vector<int> stack{0};
    std::size_t depth = 0;
    while (!stack.empty()) {
      const int entry = stack.back();
      stack.pop_back();
      if (entry < 0) {
        --depth;
        indent(out, depth);
        out += "}\n";
        continue;
      }
      open_joint(out, entry, depth);
      ++depth;
      stack.push_back(~entry);
      const std::vector<int>& children = children_[static_cast<std::size_t>(entry)];
      for (auto child = children.rbegin(); child != children.rend(); ++child)
        stack.push_back(*child);
      if (children.empty()) close_leaf(out, entry, depth);
    }
    return std::move(joints_);
  }

 private:
  static void indent(std::string& out, std::size_t depth) { out.append(depth, '\t'); }

  static void append_vector(std::string& out, const glm::dvec3& v) {
    for (int axis = 0; axis < 3; ++axis) {
      out += ' ';
      detail::append_double(out, v[axis]);
    }
  }

  void open_joint(std::string& out, int bone, std::size_t depth) {
    const auto b = static_cast<std::size_t>(bone);
    const bool root = bone == 0;
    Joint joint;
    joint.bone = bone;
    joint.positions = root || analysis_.moves[b] != 0;
    indent(out, depth);
    out += root ? "ROOT " : "JOINT ";
    out += skeleton_.bone_name(b);
    out += '\n';
    indent(out, depth);
    out += "{\n";
    indent(out, depth + 1);
    out += "OFFSET";
    append_vector(out, root ? skeleton_.root().position : skeleton_.bone(b).parent_offset);
    out += '\n';
    indent(out, depth + 1);
    out += joint.positions ? "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
                             "Xrotation\n"
                           : "CHANNELS 3 Zrotation Yrotation Xrotation\n";
    joints_.push_back(joint);
  }

  // A leaf ends at its tip: an End Site, or (varying `l`) a position-only joint there.
  void close_leaf(std::string& out, int bone, std::size_t depth) {
    const auto b = static_cast<std::size_t>(bone);
    const BoneConstants& constants = skeleton_.bone(b);
    if (analysis_.length_varies[b] == 0) {
      write_end_site(out, constants.direction * (constants.length + first_frame_[b].added_length),
                     depth);
      return;
    }
    std::string name = skeleton_.bone_name(b) + ".tip";
    while (!used_names_.insert(name).second) name += '_';
    indent(out, depth);
    out += "JOINT " + name + "\n";
    indent(out, depth);
    out += "{\n";
    indent(out, depth + 1);
    out += "OFFSET";
    append_vector(out, constants.offset);
    out += '\n';
    indent(out, depth + 1);
    out += "CHANNELS 3 Xposition Yposition Zposition\n";
    write_end_site(out, glm::dvec3(0.0), depth + 1);
    indent(out, depth);
    out += "}\n";
    joints_.push_back(Joint{bone, true, true});
  }

  static void write_end_site(std::string& out, const glm::dvec3& offset, std::size_t depth) {
    indent(out, depth);
    out += "End Site\n";
    indent(out, depth);
    out += "{\n";
    indent(out, depth + 1);
    out += "OFFSET";
    append_vector(out, offset);
    out += '\n';
    indent(out, depth);
    out += "}\n";
  }

  const Skeleton& skeleton_;
  const FrameAnalysis& analysis_;
  std::span<const LocalPose> first_frame_;
  std::vector<std::vector<int>> children_;
  std::set<std::string> used_names_;
  std::vector<Joint> joints_;
};

void write_frames(std::string& out, const Skeleton& skeleton, std::span<const LocalPose> poses,
                  std::size_t frames, const std::vector<Joint>& joints) {
  const std::size_t bones = skeleton.bone_count();
  std::vector<std::optional<glm::dvec3>> previous(joints.size());
  for (std::size_t f = 0; f < frames; ++f) {
    const std::span<const LocalPose> frame = poses.subspan(f * bones, bones);
    bool first_value = true;
    const auto append = [&](double value) {
      if (!first_value) out += ' ';
      first_value = false;
      detail::append_double(out, value);
    };
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const Joint& joint = joints[j];
      const LocalPose& pose = frame[static_cast<std::size_t>(joint.bone)];
      if (joint.tip) {
        const BoneConstants& constants = skeleton.bone(static_cast<std::size_t>(joint.bone));
        const glm::dvec3 tip = constants.direction * (constants.length + pose.added_length);
        for (int axis = 0; axis < 3; ++axis) append(tip[axis]);
        continue;
      }
      if (joint.positions)
        for (int axis = 0; axis < 3; ++axis) append(pose.translation[axis]);
      const glm::dvec3 angles = zyx_euler_degrees(pose.rotation, previous[j]);
      previous[j] = angles;
      append(angles.z);
      append(angles.y);
      append(angles.x);
    }
    out += '\n';
  }
}

}  // namespace

glm::dvec3 zyx_euler_degrees(const glm::dquat& rotation,
                             const std::optional<glm::dvec3>& previous) {
  const glm::dquat q = glm::normalize(rotation);
  const RotationMatrix m = matrix_of(q);
  constexpr double kDegrees = 180.0 / std::numbers::pi;
  // X first; then Y and Z from R Rx(-x) = Rz Ry, whose elements give both angles well
  // conditioned, so any error of X near the lock is taken up by Z instead of lost.
  const bool locked = std::hypot(m.r21, m.r22) < kGimbalLockCosine;
  const double x = locked ? (previous ? previous->x / kDegrees : 0.0) : std::atan2(m.r21, m.r22);
  const RotationMatrix n = matrix_of(q * axis_rotation(0, -x));
  const glm::dvec3 primary(x * kDegrees, std::atan2(-n.r20, n.r22) * kDegrees,
                           std::atan2(-n.r01, n.r11) * kDegrees);
  if (!previous) return primary;
  if (locked) {
    // X is fixed; Y is +-90 either way; only Z moves by whole turns.
    return {previous->x, unwrap_towards(primary.y, previous->y),
            unwrap_towards(primary.z, previous->z)};
  }
  // The same rotation: Rz(z + 180) Ry(180 - y) Rx(x + 180).
  const glm::dvec3 flipped(primary.x + 180.0, 180.0 - primary.y, primary.z + 180.0);
  const glm::dvec3 a = unwrap_towards(primary, *previous);
  const glm::dvec3 b = unwrap_towards(flipped, *previous);
  return squared_distance(b, *previous) < squared_distance(a, *previous) ? b : a;
}

std::string write_bvh(const Skeleton& skeleton, std::span<const LocalPose> poses,
                      double frame_time) {
  const std::size_t bones = skeleton.bone_count();
  if (bones == 0) invalid("the skeleton has no bones");
  if (poses.empty()) invalid("no frames (a BVH file needs at least one)");
  if (poses.size() % bones != 0)
    invalid(std::to_string(poses.size()) + " poses are not whole frames of " +
            std::to_string(bones) + " bones");
  if (!std::isfinite(frame_time) || frame_time <= 0.0)
    invalid("the frame time must be finite and > 0, got " + std::to_string(frame_time));
  const std::size_t frames = poses.size() / bones;
  const FrameAnalysis analysis = analyse(skeleton, poses, frames);

  std::string out;
  out.reserve(4096 + poses.size() * 60);
  HierarchyWriter hierarchy(skeleton, analysis, poses.first(bones));
  const std::vector<Joint> joints = hierarchy.write(out);
  out += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: ";
  detail::append_double(out, frame_time);
  out += '\n';
  write_frames(out, skeleton, poses, frames, joints);
  return out;
}

}  // namespace mocap::motion
