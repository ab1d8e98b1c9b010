#pragma once
// Helpers of the BVH writer tests: local and world poses of a motion, a reference evaluation of
// BVH text by the format's own rules (independent of parse_bvh and of the skeleton mapping), and
// the comparison of world joint positions.

#include <cmath>
#include <cstddef>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/ext/quaternion_double.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::test {

// Every frame's local poses, frame-major.
inline std::vector<LocalPose> local_poses(const Skeleton& skeleton, const AmcMotion& motion) {
  std::vector<LocalPose> poses(motion.frame_count * skeleton.bone_count());
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    DofsToLocalJob job{&skeleton, motion.frame(f), motion.angle,
                       std::span(poses).subspan(f * skeleton.bone_count(), skeleton.bone_count())};
    EXPECT_TRUE(job.Run());
  }
  return poses;
}

inline std::vector<WorldPose> world_poses(const Skeleton& skeleton,
                                          const std::vector<LocalPose>& local) {
  const std::size_t bones = skeleton.bone_count();
  std::vector<WorldPose> world(local.size());
  for (std::size_t f = 0; f < local.size() / bones; ++f) {
    LocalToWorldJob job{&skeleton, std::span(local).subspan(f * bones, bones),
                        std::span(world).subspan(f * bones, bones)};
    EXPECT_TRUE(job.Run());
  }
  return world;
}

// Diagonal of the box around the root and every tip at the zero pose: "the skeleton's size".
inline double skeleton_size(const Skeleton& skeleton) {
  std::vector<double> zero(skeleton.channel_count(), 0.0);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  DofsToLocalJob{&skeleton, zero, AngleUnit::degrees, local}.Run();
  LocalToWorldJob{&skeleton, local, world}.Run();
  glm::dvec3 low = world[0].origin, high = world[0].origin;
  for (const WorldPose& pose : world) {
    low = glm::min(low, glm::min(pose.origin, pose.tip));
    high = glm::max(high, glm::max(pose.origin, pose.tip));
  }
  return glm::distance(low, high);
}

// World positions per frame of every BVH joint (by name) and of every End Site (by its joint's
// name), evaluated as the format defines: a joint's transform is its parent's, then the
// translation (its position channels, else its OFFSET), then the rotation channels in file
// order, first outermost.
struct BvhWorld {
  std::vector<std::map<std::string, glm::dvec3>> joints;
  std::vector<std::map<std::string, glm::dvec3>> end_sites;
};

inline std::string trimmed(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t\r") - first + 1);
}

inline BvhWorld evaluate_bvh_text(const std::string& text) {
  struct Node {
    std::string name;
    int parent = -1;
    glm::dvec3 offset{0.0};
    std::vector<std::string> channels;
    bool has_end = false;
    glm::dvec3 end{0.0};
  };
  std::vector<Node> nodes;
  std::vector<int> open;  // joints whose '{' is open; -2 marks an End Site
  std::istringstream in(text);
  std::string line;
  bool pending_end = false;
  while (std::getline(in, line)) {
    line = trimmed(line);
    if (line == "MOTION") break;
    if (line.rfind("ROOT ", 0) == 0 || line.rfind("JOINT ", 0) == 0) {
      Node node;
      node.name = trimmed(line.substr(line.find(' ') + 1));
      node.parent = open.empty() ? -1 : open.back();
      nodes.push_back(node);
    } else if (line == "End Site") {
      pending_end = true;
    } else if (line == "{") {
      open.push_back(pending_end ? -2 : static_cast<int>(nodes.size()) - 1);
      pending_end = false;
    } else if (line == "}") {
      open.pop_back();
    } else if (line.rfind("OFFSET", 0) == 0) {
      std::istringstream values(line.substr(6));
      glm::dvec3 v;
      values >> v.x >> v.y >> v.z;
      if (open.back() == -2) {
        Node& owner = nodes[static_cast<std::size_t>(open[open.size() - 2])];
        owner.has_end = true;
        owner.end = v;
      } else {
        nodes.back().offset = v;
      }
    } else if (line.rfind("CHANNELS", 0) == 0) {
      std::istringstream values(line.substr(8));
      int count = 0;
      values >> count;
      for (int k = 0; k < count; ++k) {
        std::string channel;
        values >> channel;
        nodes.back().channels.push_back(channel);
      }
    }
  }
  std::size_t frames = 0;
  std::getline(in, line);
  frames = std::stoul(line.substr(line.find(':') + 1));
  std::getline(in, line);  // Frame Time
  BvhWorld result;
  for (std::size_t f = 0; f < frames; ++f) {
    std::getline(in, line);
    std::istringstream values(line);
    std::vector<glm::dquat> rotation(nodes.size());
    std::vector<glm::dvec3> origin(nodes.size());
    std::map<std::string, glm::dvec3> joints, ends;
    for (std::size_t j = 0; j < nodes.size(); ++j) {
      const Node& node = nodes[j];
      glm::dvec3 translation = node.offset;
      glm::dquat local(1.0, 0.0, 0.0, 0.0);
      for (const std::string& channel : node.channels) {
        double value = 0.0;
        values >> value;
        const int axis = axis_index(channel[0]);
        if (channel.find("position") != std::string::npos) {
          translation[axis] = value;
        } else {
          local = local * axis_rotation(axis, value * M_PI / 180.0);
        }
      }
      if (node.parent < 0) {
        rotation[j] = local;
        origin[j] = translation;
      } else {
        const auto p = static_cast<std::size_t>(node.parent);
        rotation[j] = rotation[p] * local;
        origin[j] = origin[p] + rotation[p] * translation;
      }
      joints[node.name] = origin[j];
      if (node.has_end) ends[node.name] = origin[j] + rotation[j] * node.end;
    }
    result.joints.push_back(std::move(joints));
    result.end_sites.push_back(std::move(ends));
  }
  return result;
}

// World joint positions of a pose: every bone's origin by its name, and every leaf's tip.
struct JointPositions {
  std::map<std::string, glm::dvec3> origins;
  std::map<std::string, glm::dvec3> leaf_tips;
};

inline std::vector<JointPositions> joint_positions(const Skeleton& skeleton,
                                                   const std::vector<WorldPose>& world) {
  const std::size_t bones = skeleton.bone_count();
  std::vector<char> leaf(bones, 1);
  for (std::size_t b = 1; b < bones; ++b)
    leaf[static_cast<std::size_t>(skeleton.bone(b).parent)] = 0;
  std::vector<JointPositions> frames(world.size() / bones);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    for (std::size_t b = 0; b < bones; ++b) {
      const WorldPose& pose = world[f * bones + b];
      frames[f].origins[skeleton.bone_name(b)] = pose.origin;
      if (leaf[b] != 0) frames[f].leaf_tips[skeleton.bone_name(b)] = pose.tip;
    }
  }
  return frames;
}

}  // namespace mocap::motion::test
