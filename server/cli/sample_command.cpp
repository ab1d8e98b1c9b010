// `mocap sample SKEL.asf MOTION.amc --mode raw --times 0,0.5 --json`: poses at arbitrary times.

#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "number_list.hpp"
#include "pose_json.hpp"
#include "pose_sampler.hpp"

namespace mocap::cli {

namespace {

struct SampleOptions {
  std::string asf_path;
  std::string amc_path;
  std::string mode = "raw";
  SampleSettings settings;
  double fps = 120.0;
  std::string times;
  bool json = false;
};

int run_sample(const SampleOptions& options) {
  // Cheap checks first: fit and loop modes build their clip in make_pose_sampler.
  const std::vector<double> times = parse_number_list(options.times, "--times");
  const LoadedClip clip = load_clip(options.asf_path, options.amc_path, options.fps);
  const std::unique_ptr<PoseSampler> sampler =
      make_pose_sampler(options.mode, clip, options.settings);
  for (const double t : times) {
    if (t < sampler->begin_time() && std::isinf(sampler->end_time()))
      throw UsageError("--times: " + format_double(t) +
                       " s is before the start of the cycle: mode " + options.mode +
                       " takes any time >= " + format_double(sampler->begin_time()) + " s");
    if (t < sampler->begin_time() || t > sampler->end_time())
      throw UsageError("--times: " + format_double(t) + " s is outside the clip: mode " +
                       options.mode + " covers [" + format_double(sampler->begin_time()) + ", " +
                       format_double(sampler->end_time()) + "] s at " + format_double(options.fps) +
                       " fps");
  }

  const motion::AsfSkeleton& asf = clip.skeleton.asf;
  const std::vector<int> tips = breadth_first_bones(asf);
  if (options.json) {
    JsonWriter json;
    json.begin_object();
    write_bone_names(json, asf);
    json.key("samples").begin_array();
    for (const double t : times) {
      json.begin_object();
      json.key("time").value(t);
      write_root_and_tips(json, asf, tips, sampler->sample(t));
      json.end_object();
    }
    json.end_array();
    json.end_object();
    std::cout << json.str() << '\n';
    return kExitOk;
  }

  std::string out;
  for (const double t : times) {
    const auto world = sampler->sample(t);
    const auto point = [](const glm::dvec3& p) {
      return format_double(p.x) + " " + format_double(p.y) + " " + format_double(p.z);
    };
    out += "time " + format_double(t) + "\n  root " + point(world[0].origin) + "\n";
    for (const int b : tips)
      out += "  " + asf.bones[static_cast<std::size_t>(b)].name + " " +
             point(world[static_cast<std::size_t>(b)].tip) + "\n";
  }
  std::cout << out;
  return kExitOk;
}

}  // namespace

Command add_sample_command(CLI::App& parent) {
  auto options = std::make_shared<SampleOptions>();
  CLI::App* app =
      parent.add_subcommand("sample", "Root and bone-tip world positions at arbitrary times");
  app->add_option("skeleton", options->asf_path, "ASF skeleton file")->required();
  app->add_option("motion", options->amc_path, "AMC motion file")->required();
  std::string mode_help = "Sampling mode:";
  for (const SampleMode& mode : sample_modes())
    mode_help += " " + mode.name + " = " + mode.description + ";";
  app->add_option("--mode", options->mode, mode_help)
      ->check(CLI::IsMember(sample_mode_names()))
      ->capture_default_str();
  app->add_option("--tolerance", options->settings.tolerance,
                  "fit: largest world distance (ASF length units) from the raw pose; loop: "
                  "curve fit tolerance (see `mocap loop --help`)");
  app->add_option("--loop", options->settings.loop,
                  "loop: cycle window A:B (0-based frames) or 'auto'");
  app->add_option("--fps", options->fps, "Frame rate of the AMC (frame i is at i / fps)")
      ->capture_default_str();
  app->add_option("--times", options->times, "Comma-separated times in seconds")->required();
  app->add_flag("--json", options->json, "Print JSON (same number format as `mocap fk`)");
  return {app, [options] { return run_sample(*options); }};
}

}  // namespace mocap::cli
