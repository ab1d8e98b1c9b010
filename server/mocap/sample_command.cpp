// `mocap sample SKEL.asf MOTION.amc --mode raw --times 0,0.5 --json`: poses at arbitrary times.

#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "channel_names.hpp"
#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "multilevel_cli.hpp"
#include "number_list.hpp"
#include "pose_json.hpp"
#include "pose_sampler.hpp"
#include "retarget_clip.hpp"

namespace mocap::cli {

namespace {

struct SampleOptions {
  std::string asf_path;
  std::string amc_path;
  std::string mode = "raw";
  SampleSettings settings;
  double fps = 120.0;
  std::string times;
  std::string kind = "tips";  // tips | dof_values
  bool json = false;
  std::string retarget;       // target ASF; empty: play on the motion's own skeleton
  std::string levels;         // --levels 0-2
  std::string level_weights;  // --level-weights 1,1,0.5
};

// --kind dof_values: {"channels": ["root.tx", ...], "samples": [{"time": t, "values": [...]}]}
// in the AMC frame layout and units, or one "bone.dof value" line per channel.
void print_channels(const motion::Skeleton& skeleton, const std::vector<double>& times,
                    PoseSampler& sampler, bool as_json) {
  const std::vector<ChannelName> names = channel_names(skeleton);
  if (as_json) {
    JsonWriter json;
    json.begin_object();
    json.key("channels").begin_array();
    for (const ChannelName& name : names) json.value(name.label());
    json.end_array();
    json.key("samples").begin_array();
    for (const double t : times) {
      json.begin_object();
      json.key("time").value(t);
      json.key("values").begin_array();
      for (const double value : sampler.channels(t)) json.value(value);
      json.end_array();
      json.end_object();
    }
    json.end_array();
    json.end_object();
    std::cout << json.str() << '\n';
    return;
  }
  std::string out;
  for (const double t : times) {
    out += "time " + format_double(t) + "\n";
    const std::span<const double> values = sampler.channels(t);
    for (std::size_t c = 0; c < names.size(); ++c)
      out += "  " + names[c].label() + " " + format_double(values[c]) + "\n";
  }
  std::cout << out;
}

int run_sample(const SampleOptions& options) {
  // Cheap checks first: fit and loop modes build their clip in make_pose_sampler.
  const std::vector<double> times = parse_number_list(options.times, "--times");
  const std::optional<std::vector<double>> level_weights =
      parse_level_selection(options.levels, options.level_weights);
  if (level_weights && options.mode != "raw" && options.mode != "fit")
    throw UsageError(
        "--levels/--level-weights: band-limited motion comes from the multilevel "
        "fit of the clip; use --mode fit (or raw, the default), not " +
        options.mode);
  if (level_weights && options.kind == "dof_values")
    throw UsageError("--kind dof_values: --levels/--level-weights sample world poses only");
  const LoadedMotion loaded = load_motion(options.asf_path, options.amc_path, options.fps);
  std::optional<RetargetedClip> retargeted;
  if (!options.retarget.empty())
    retargeted.emplace(
        retarget_loaded_clip(loaded, load_skeleton(options.retarget), loaded.clip.origin.fps));
  const motion::Clip& clip = retargeted ? retargeted->clip : loaded.clip;
  SampleSettings settings = options.settings;
  if (retargeted) settings.retargeted_from = &loaded.clip;
  const std::unique_ptr<PoseSampler> sampler =
      level_weights ? make_multilevel_sampler(
                          fit_loaded_multilevel(clip, options.settings.tolerance.value_or(0.01)),
                          *level_weights)
                    : make_pose_sampler(options.mode, clip, settings);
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

  if (options.kind == "dof_values") {
    print_channels(clip.skeleton, times, *sampler, options.json);
    return kExitOk;
  }
  const motion::AsfSkeleton& asf = clip.asf;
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
    out += "time " + format_double(t) + "\n" + root_and_tips_text(asf, tips, sampler->sample(t));
  }
  std::cout << out;
  return kExitOk;
}

}  // namespace

Command add_sample_command(CLI::App& parent) {
  auto options = std::make_shared<SampleOptions>();
  CLI::App* app =
      parent.add_subcommand("sample", "Root and bone-tip world positions at arbitrary times");
  add_clip_files(*app, options->asf_path, options->amc_path);
  std::string mode_help = "Sampling mode:";
  for (const SampleMode& mode : sample_modes())
    mode_help += " " + mode.name + " = " + mode.description + ";";
  app->add_option("--mode", options->mode, mode_help)
      ->check(CLI::IsMember(sample_mode_names()))
      ->capture_default_str();
  app->add_option("--tolerance", options->settings.tolerance,
                  "fit: largest world distance (ASF length units) from the raw pose; loop: "
                  "curve fit tolerance (see `mocap loop --help`)");
  app->add_option(
      "--loop", options->settings.loop,
      "loop: cycle window A:B (0-based frames), 'auto' (holding the action) or 'auto-any'");
  add_fps_option(*app, options->fps);
  app->add_option("--times", options->times, "Comma-separated times in seconds")->required();
  app->add_option("--kind", options->kind,
                  "What to print: tips = root and bone-tip world positions; dof_values = the "
                  "channels in AMC order and units (loop: the root's translation and ry "
                  "accumulate over cycles)")
      ->check(CLI::IsMember({"tips", "dof_values"}))
      ->capture_default_str();
  app->add_option("--retarget", options->retarget,
                  "Play the motion on this ASF skeleton (same bones, other lengths) without foot "
                  "skate, as `mocap retarget` does");
  add_json_flag(*app, options->json, "Print JSON (same number format as `mocap fk`)");
  app->add_option("--levels", options->levels,
                  "Band-limited motion: fit multilevel B-splines (to --tolerance, default 0.01) "
                  "and sum only these levels, e.g. 0-2 or 0,3-4 (level 0 is the coarsest)");
  app->add_option("--level-weights", options->level_weights,
                  "Like --levels with a weight per level, e.g. 1,1,0.5 (missing levels: 0)");
  return {app, [options] { return run_sample(*options); }};
}

}  // namespace mocap::cli
