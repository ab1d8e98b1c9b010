// mocap-test-bvh-world FILE.bvh: reads a BVH with the library and prints, as JSON, every
// frame's world position of every joint (the origin of its bone) and of every End Site (the tip
// of its bone), for bvh_reference_fk.py to check against an FK written without the library.
//
//   {"joints": [names in file order], "end_sites": [names of the joints that have one],
//    "frames": [{"joints": [[x, y, z], ...], "end_sites": [[x, y, z], ...]}, ...]}

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "mocap/jsontext/json_text.hpp"
#include "mocap/motion/bvh.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace {

using mocap::jsontext::format_double;
using mocap::jsontext::json_quote;

std::string point(const glm::dvec3& p) {
  return "[" + format_double(p.x) + ", " + format_double(p.y) + ", " + format_double(p.z) + "]";
}

int dump(const char* path) {
  namespace motion = mocap::motion;
  const motion::BvhMotion bvh = motion::read_bvh_file(path);
  const motion::Skeleton skeleton(bvh.skeleton);
  std::string out = "{\"joints\": [";
  std::string end_sites;
  for (std::size_t j = 0; j < bvh.joints.size(); ++j) {
    out += (j ? ", " : "") + json_quote(bvh.joints[j].name);
    if (bvh.joints[j].end_site_bone >= 0) {
      end_sites += (end_sites.empty() ? "" : ", ") + json_quote(bvh.joints[j].name);
    }
  }
  out += "], \"end_sites\": [" + end_sites + "], \"frames\": [";
  std::vector<motion::LocalPose> local(skeleton.bone_count());
  std::vector<motion::WorldPose> world(skeleton.bone_count());
  for (std::size_t f = 0; f < bvh.motion.frame_count; ++f) {
    const motion::DofsToLocalJob to_local{&skeleton, bvh.motion.frame(f), bvh.motion.angle, local};
    const motion::LocalToWorldJob to_world{&skeleton, local, world};
    if (!to_local.Run() || !to_world.Run()) {
      std::fprintf(stderr, "the pose jobs refused frame %zu\n", f);
      return 1;
    }
    out += f ? ", {\"joints\": [" : "{\"joints\": [";
    std::string tips;
    for (std::size_t j = 0; j < bvh.joints.size(); ++j) {
      const motion::BvhJoint& joint = bvh.joints[j];
      out += (j ? ", " : "") + point(world[static_cast<std::size_t>(joint.bone)].origin);
      if (joint.end_site_bone >= 0) {
        tips += (tips.empty() ? "" : ", ") +
                point(world[static_cast<std::size_t>(joint.end_site_bone)].tip);
      }
    }
    out += "], \"end_sites\": [" + tips + "]}";
  }
  out += "]}\n";
  std::fwrite(out.data(), 1, out.size(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: mocap-test-bvh-world FILE.bvh\n");
    return 2;
  }
  try {
    return dump(argv[1]);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s\n", error.what());
    return 1;
  }
}
