#include "pose_text.hpp"

#include <cstddef>
#include <stdexcept>

#include "json_text.hpp"

namespace mocap::ctl {

std::string format_pose_lines(const protocol::Skeleton& skeleton,
                              const protocol::PoseLayout& layout, std::span<const double> values) {
  std::string out;
  std::size_t next = 0;
  for (std::size_t i = 0; i < layout.bones.size(); ++i) {
    const std::size_t bone = layout.bones[i];
    out += "  " + (bone < skeleton.bones.size() ? skeleton.bones[bone].name
                                                : "bone#" + std::to_string(bone));
    for (std::size_t v = 0; v < layout.values_per_bone[i] && next < values.size(); ++v)
      out += " " + format_double(values[next++]);
    out += '\n';
  }
  return out;
}

std::vector<std::size_t> breadth_first_bones(const protocol::Skeleton& skeleton) {
  std::vector<std::vector<std::size_t>> children(skeleton.bones.size());
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b) {
    const std::int32_t parent = skeleton.bones[b].parent;
    if (parent >= 0 && static_cast<std::size_t>(parent) < skeleton.bones.size())
      children[static_cast<std::size_t>(parent)].push_back(b);
  }
  std::vector<std::size_t> order;
  if (skeleton.bones.empty()) return order;
  std::vector<std::size_t> queue{0};
  for (std::size_t next = 0; next < queue.size(); ++next)
    for (const std::size_t child : children[queue[next]]) {
      order.push_back(child);
      queue.push_back(child);
    }
  return order;
}

namespace {

std::string point_json(std::span<const double> xyz) {
  return "[" + format_double(xyz[0]) + ", " + format_double(xyz[1]) + ", " + format_double(xyz[2]) +
         "]";
}

}  // namespace

std::string sample_json(const protocol::Skeleton& skeleton, std::span<const double> times,
                        const protocol::Poses& tips, std::span<const double> root_origins) {
  const protocol::PoseLayout& layout = tips.layout;
  const std::size_t per_pose = layout.values_per_pose();
  if (layout.kind != protocol::PoseKind::world_tips || layout.velocities ||
      per_pose != 3 * layout.bones.size() || tips.clip_times.size() != times.size() ||
      root_origins.size() != 3 * times.size())
    throw std::runtime_error("server returned poses that do not match the world_tips query");
  // Where each skeleton bone's tip sits within one pose.
  std::vector<std::size_t> slot(skeleton.bones.size(), per_pose);
  for (std::size_t i = 0; i < layout.bones.size(); ++i)
    if (layout.bones[i] < slot.size()) slot[layout.bones[i]] = 3 * i;
  const std::vector<std::size_t> order = breadth_first_bones(skeleton);
  for (const std::size_t bone : order)
    if (slot[bone] == per_pose)
      throw std::runtime_error("server omitted bone '" + skeleton.bones[bone].name +
                               "' from the world_tips poses");

  std::string out = "{\"bones\": [";
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b)
    out += (b > 1 ? ", " : "") + json_quote(skeleton.bones[b].name);
  out += "], \"samples\": [";
  for (std::size_t t = 0; t < times.size(); ++t) {
    const std::span<const double> pose(tips.values.data() + t * per_pose, per_pose);
    out += (t > 0 ? ", " : "");
    out += "{\"time\": " + format_double(times[t]) +
           ", \"root\": " + point_json(root_origins.subspan(3 * t, 3)) + ", \"tips\": {";
    bool first = true;
    for (const std::size_t bone : order) {
      out += (first ? "" : ", ") + json_quote(skeleton.bones[bone].name) + ": " +
             point_json(pose.subspan(slot[bone], 3));
      first = false;
    }
    out += "}}";
  }
  out += "]}";
  return out;
}

}  // namespace mocap::ctl
