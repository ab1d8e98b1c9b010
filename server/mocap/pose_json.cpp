#include "pose_json.hpp"

#include <cstddef>

namespace mocap::cli {

std::vector<int> breadth_first_bones(const motion::AsfSkeleton& skeleton) {
  const std::vector<std::vector<int>> children = skeleton.children();
  std::vector<int> order;
  if (skeleton.bones.empty()) return order;
  order.reserve(skeleton.bones.size());
  std::vector<int> queue{0};
  for (std::size_t next = 0; next < queue.size(); ++next) {
    for (const int child : children[static_cast<std::size_t>(queue[next])]) {
      order.push_back(child);
      queue.push_back(child);
    }
  }
  return order;
}

void write_bone_names(JsonWriter& json, const motion::AsfSkeleton& skeleton) {
  json.key("bones").begin_array();
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b) json.value(skeleton.bones[b].name);
  json.end_array();
}

void write_root_and_tips(JsonWriter& json, const motion::AsfSkeleton& skeleton,
                         std::span<const int> tip_order, std::span<const motion::WorldPose> world) {
  json.key("root").value(world[0].origin);
  json.key("tips").begin_object();
  for (const int bone : tip_order) {
    const auto b = static_cast<std::size_t>(bone);
    json.key(skeleton.bones[b].name).value(world[b].tip);
  }
  json.end_object();
}

std::string root_and_tips_text(const motion::AsfSkeleton& skeleton, std::span<const int> tip_order,
                               std::span<const motion::WorldPose> world) {
  const auto point = [](const glm::dvec3& p) {
    return format_double(p.x) + " " + format_double(p.y) + " " + format_double(p.z);
  };
  std::string out = "  root " + point(world[0].origin) + "\n";
  for (const int bone : tip_order) {
    const auto b = static_cast<std::size_t>(bone);
    out += "  " + skeleton.bones[b].name + " " + point(world[b].tip) + "\n";
  }
  return out;
}

}  // namespace mocap::cli
