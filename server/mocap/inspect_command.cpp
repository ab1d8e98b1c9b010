// `mocap inspect SKEL.asf [MOTION.amc]` or `mocap inspect FILE.bvh`: what a skeleton (and
// motion) contains.

#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/bvh.hpp"

namespace mocap::cli {

namespace {

struct InspectOptions {
  std::string asf_path;
  std::string amc_path;  // empty: skeleton only
  double fps = 120.0;
  bool json = false;
};

std::string dof_list(const motion::AsfBone& bone) {
  std::string text;
  for (const motion::Dof dof : bone.dofs) {
    if (!text.empty()) text += ' ';
    text += motion::dof_name(dof);
  }
  return text.empty() ? "-" : text;
}

const char* angle_unit_name(motion::AngleUnit unit) {
  return unit == motion::AngleUnit::degrees ? "deg" : "rad";
}

double duration_of(const motion::AmcMotion& amc, double fps) {
  return amc.frame_count == 0 ? 0.0 : static_cast<double>(amc.frame_count - 1) / fps;
}

void print_hierarchy(std::ostream& out, const motion::AsfSkeleton& skeleton,
                     const std::vector<std::vector<int>>& children, int bone, int depth) {
  out << std::string(static_cast<std::size_t>(2 * depth + 2), ' ')
      << skeleton.bones[static_cast<std::size_t>(bone)].name << '\n';
  for (const int child : children[static_cast<std::size_t>(bone)])
    print_hierarchy(out, skeleton, children, child, depth + 1);
}

void print_text(const InspectOptions& options, const motion::AsfSkeleton& skeleton,
                const motion::AmcMotion* amc) {
  std::ostringstream out;
  out << "skeleton " << options.asf_path << ": name '" << skeleton.name << "', version '"
      << skeleton.version << "', units mass " << skeleton.units.mass << " length "
      << skeleton.units.length << " angle " << angle_unit_name(skeleton.units.angle) << '\n';
  out << "bones: " << skeleton.bones.size() << " (root + " << skeleton.bones.size() - 1 << ")\n";
  out << "  " << std::left << std::setw(4) << "id" << std::setw(12) << "name" << std::setw(12)
      << "parent" << std::setw(20) << "dofs"
      << "length\n";
  for (const motion::AsfBone& bone : skeleton.bones) {
    const std::string parent =
        bone.parent < 0 ? "-" : skeleton.bones[static_cast<std::size_t>(bone.parent)].name;
    out << "  " << std::setw(4) << bone.id << std::setw(12) << bone.name << std::setw(12) << parent
        << std::setw(20) << dof_list(bone) << bone.length << '\n';
  }
  out << "hierarchy:\n";
  if (!skeleton.bones.empty()) print_hierarchy(out, skeleton, skeleton.children(), 0, 0);
  if (amc != nullptr) {
    out << "motion " << options.amc_path << ": " << amc->frame_count << " frames (labels "
        << amc->first_frame_label << ".."
        << amc->first_frame_label + static_cast<long long>(amc->frame_count) - 1 << "), "
        << amc->channels_per_frame << " channels per frame, duration "
        << duration_of(*amc, options.fps) << " s at " << options.fps << " fps\n";
  }
  std::cout << out.str();
}

void print_json(const InspectOptions& options, const motion::AsfSkeleton& skeleton,
                const motion::AmcMotion* amc) {
  JsonWriter json;
  json.begin_object();
  json.key("skeleton").begin_object();
  json.key("file").value(options.asf_path);
  json.key("name").value(skeleton.name);
  json.key("version").value(skeleton.version);
  json.key("units").begin_object();
  json.key("mass").value(skeleton.units.mass);
  json.key("length").value(skeleton.units.length);
  json.key("angle").value(angle_unit_name(skeleton.units.angle));
  json.end_object();
  json.key("bones").begin_array();
  for (const motion::AsfBone& bone : skeleton.bones) {
    json.begin_object();
    json.key("name").value(bone.name);
    if (bone.parent < 0) {
      json.key("parent").null();
    } else {
      json.key("parent").value(skeleton.bones[static_cast<std::size_t>(bone.parent)].name);
    }
    json.key("dofs").begin_array();
    for (const motion::Dof dof : bone.dofs) json.value(motion::dof_name(dof));
    json.end_array();
    json.key("length").value(bone.length);
    json.end_object();
  }
  json.end_array();
  json.key("hierarchy").begin_object();
  const auto children = skeleton.children();
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    if (children[b].empty()) continue;
    json.key(skeleton.bones[b].name).begin_array();
    for (const int child : children[b])
      json.value(skeleton.bones[static_cast<std::size_t>(child)].name);
    json.end_array();
  }
  json.end_object();
  json.end_object();
  if (amc != nullptr) {
    json.key("motion").begin_object();
    json.key("file").value(options.amc_path);
    json.key("frames").value(static_cast<std::uint64_t>(amc->frame_count));
    json.key("first_frame_label").value(amc->first_frame_label);
    json.key("channels_per_frame").value(static_cast<std::uint64_t>(amc->channels_per_frame));
    json.key("fps").value(options.fps);
    json.key("duration").value(duration_of(*amc, options.fps));
    json.end_object();
  }
  json.end_object();
  std::cout << json.str() << '\n';
}

// A BVH file is skeleton and motion in one, at its own frame rate.
int inspect_bvh(InspectOptions options) {
  if (!options.amc_path.empty())
    throw UsageError("a BVH file carries its motion: give no motion file after " +
                     options.asf_path);
  const motion::BvhMotion bvh = motion::read_bvh_file(options.asf_path);
  options.amc_path = options.asf_path;
  options.fps = bvh.fps();
  if (options.json) {
    print_json(options, bvh.skeleton, &bvh.motion);
  } else {
    print_text(options, bvh.skeleton, &bvh.motion);
  }
  return kExitOk;
}

int run_inspect(const InspectOptions& options) {
  if (motion::is_bvh_path(options.asf_path)) return inspect_bvh(options);
  check_fps(options.fps);
  // Parse only: inspect should describe files even when they are not fit for playback.
  const motion::AsfSkeleton skeleton = motion::read_asf_file(options.asf_path);
  std::unique_ptr<motion::AmcMotion> amc;
  if (!options.amc_path.empty())
    amc = std::make_unique<motion::AmcMotion>(motion::read_amc_file(options.amc_path, skeleton));
  if (options.json) {
    print_json(options, skeleton, amc.get());
  } else {
    print_text(options, skeleton, amc.get());
  }
  return kExitOk;
}

}  // namespace

Command add_inspect_command(CLI::App& parent) {
  auto options = std::make_shared<InspectOptions>();
  CLI::App* app = parent.add_subcommand(
      "inspect", "Describe a skeleton (bones, dofs, lengths, hierarchy) and optionally a motion");
  app->add_option("skeleton", options->asf_path, "ASF skeleton file, or a BVH file")->required();
  app->add_option("motion", options->amc_path, "AMC motion file (optional; none after a BVH)");
  app->add_option("--fps", options->fps, "Frame rate for the duration (time of the last frame)")
      ->capture_default_str();
  add_json_flag(*app, options->json);
  return {app, [options] { return run_inspect(*options); }};
}

}  // namespace mocap::cli
