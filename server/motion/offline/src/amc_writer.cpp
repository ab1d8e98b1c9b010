// AMC writer: bones in the file's original order, shortest round-trip numbers.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/motion/amc.hpp"
#include "text_scanner.hpp"

namespace mocap::motion {

namespace {

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("write_amc: " + what);
}

// The motion must match the skeleton's channel layout, as parse_amc produces it.
void validate(const AmcMotion& motion, const AsfSkeleton& skeleton) {
  std::size_t offset = 0;
  if (motion.channel_offset.size() != skeleton.bones.size()) {
    invalid("channel_offset has " + std::to_string(motion.channel_offset.size()) +
            " entries but the skeleton has " + std::to_string(skeleton.bones.size()) + " bones");
  }
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    if (motion.channel_offset[b] != offset) {
      invalid("channel_offset of bone '" + skeleton.bones[b].name +
              "' does not match the skeleton");
    }
    offset += skeleton.bones[b].dofs.size();
  }
  if (motion.channels_per_frame != offset)
    invalid("channels_per_frame does not match the skeleton");
  if (motion.values.size() != motion.frame_count * motion.channels_per_frame) {
    invalid("values.size() != frame_count * channels_per_frame");
  }
  if (motion.frame_count == 0) invalid("no frames (an AMC file needs at least one)");
  const long long last_label = static_cast<long long>(motion.first_frame_label) +
                               static_cast<long long>(motion.frame_count) - 1;
  if (last_label > 2147483647LL) invalid("frame labels would overflow int");
  for (const double value : motion.values) {
    if (!std::isfinite(value)) invalid("values contain NaN or inf");
  }
  for (const int bone : motion.file_bone_order) {
    if (bone < 0 || static_cast<std::size_t>(bone) >= skeleton.bones.size()) {
      invalid("file_bone_order holds an index out of range");
    }
  }
  for (const AsfBone& bone : skeleton.bones) {
    const bool has_blank = std::any_of(bone.name.begin(), bone.name.end(),
                                       [](char c) { return detail::is_blank(c) || c == '\n'; });
    if (bone.name.empty() || bone.name.front() == '#' || has_blank) {
      invalid("bone name '" + bone.name + "' cannot be written");
    }
  }
}

// The file's order first, then any animated bone it did not list (skeleton order).
std::vector<int> line_order(const AmcMotion& motion, const AsfSkeleton& skeleton) {
  std::vector<char> listed(skeleton.bones.size(), 0);
  std::vector<int> order;
  for (const int bone : motion.file_bone_order) {
    if (listed[static_cast<std::size_t>(bone)]) invalid("file_bone_order lists a bone twice");
    listed[static_cast<std::size_t>(bone)] = 1;
    order.push_back(bone);
  }
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    if (!listed[b] && !skeleton.bones[b].dofs.empty()) order.push_back(static_cast<int>(b));
  }
  return order;
}

}  // namespace

std::string write_amc(const AmcMotion& motion, const AsfSkeleton& skeleton) {
  validate(motion, skeleton);
  const std::vector<int> order = line_order(motion, skeleton);

  std::string out;
  out.reserve(256 + motion.values.size() * 10 + motion.frame_count * order.size() * 10);
  std::string_view comment = motion.header_comment;
  if (!comment.empty()) {
    while (true) {
      const std::size_t newline = comment.find('\n');
      out += '#';
      out += comment.substr(0, newline);
      out += '\n';
      if (newline == std::string_view::npos) break;
      comment.remove_prefix(newline + 1);
    }
  }
  if (motion.fully_specified) out += ":FULLY-SPECIFIED\n";
  if (motion.force_all_joints_3dof) out += ":FORCE-ALL-JOINTS-BE-3DOF\n";
  out += motion.angle == AngleUnit::degrees ? ":DEGREES\n" : ":RADIANS\n";

  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    out += std::to_string(static_cast<long long>(motion.first_frame_label) +
                          static_cast<long long>(f));
    out += '\n';
    const std::span<const double> frame = motion.frame(f);
    for (const int bone : order) {
      const auto b = static_cast<std::size_t>(bone);
      const std::size_t dof_count = skeleton.bones[b].dofs.size();
      out += skeleton.bones[b].name;
      for (std::size_t k = 0; k < dof_count; ++k) {
        out += ' ';
        detail::append_double(out, frame[motion.channel_offset[b] + k]);
      }
      if (motion.force_all_joints_3dof) {
        for (std::size_t k = dof_count; k < 3; ++k) out += " 0";
      }
      out += '\n';
    }
  }
  return out;
}

}  // namespace mocap::motion
