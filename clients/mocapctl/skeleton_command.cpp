// `mocapctl skeleton CLIP`: the clip's ASF skeleton as the server holds it (GET_SKELETON).

#include <iostream>
#include <memory>
#include <string>

#include "command.hpp"
#include "json_text.hpp"

namespace mocap::ctl {

namespace {

std::string triple(const std::array<double, 3>& v) {
  return format_double(v[0]) + " " + format_double(v[1]) + " " + format_double(v[2]);
}

int run_skeleton(const GlobalOptions& global, const std::string& clip_name) {
  client::Client client = connect(global);
  const protocol::Skeleton skeleton = client.get_skeleton(clip_name);
  std::string out = "clip " + skeleton.clip + "\nname " + skeleton.name + "\nlength_unit " +
                    format_double(skeleton.length_unit) + "\nangle_unit " +
                    std::string(protocol::angle_unit_name(skeleton.angle_unit)) +
                    "\nroot_position " + triple(skeleton.root_position) + "\nroot_orientation " +
                    triple(skeleton.root_orientation) + "\nbones " +
                    std::to_string(skeleton.bones.size()) + "\n";
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    const protocol::Bone& bone = skeleton.bones[b];
    const std::string parent =
        bone.parent >= 0 ? skeleton.bones[static_cast<std::size_t>(bone.parent)].name : "-";
    out += "  " + std::to_string(b) + " " + bone.name + " parent " + parent + " length " +
           format_double(bone.length) + " direction " + triple(bone.direction) + " axis " +
           triple(bone.axis) + " " + std::string(bone.axis_order.begin(), bone.axis_order.end()) +
           " dofs";
    if (bone.dofs.empty()) out += " -";
    for (std::size_t d = 0; d < bone.dofs.size(); ++d) {
      out += " " + std::string(protocol::dof_name(bone.dofs[d]));
      if (!bone.limits.empty())
        out +=
            "[" + format_double(bone.limits[d].min) + "," + format_double(bone.limits[d].max) + "]";
    }
    out += '\n';
  }
  std::cout << out;
  return kExitOk;
}

}  // namespace

Command add_skeleton_command(CLI::App& parent, const GlobalOptions& global) {
  auto clip = std::make_shared<std::string>();
  CLI::App* app = parent.add_subcommand("skeleton", "Show a clip's skeleton (GET_SKELETON)");
  add_clip_argument(*app, *clip);
  return {app, [&global, clip] { return run_skeleton(global, *clip); }};
}

}  // namespace mocap::ctl
