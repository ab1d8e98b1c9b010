// `mocap export SKEL [MOTION] --format bvh|amc|csv [--mode raw|fit|loop] --out FILE`: write what
// the server would play (the raw frames, the fitted clip, N cycles of the travelling loop, a
// retargeted clip) as a BVH file, as AMC against its ASF, or as CSV. docs/export.md.

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "clip_building.hpp"
#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/clip_export.hpp"
#include "mocap/motion/clip_sampler.hpp"
#include "output_file.hpp"
#include "progress_line.hpp"
#include "retarget_clip.hpp"

namespace mocap::cli {

namespace {

constexpr double kDefaultFitTolerance = 0.01;  // as mocapd's fit_tolerance example and --levels

struct ExportOptions {
  std::string asf_path;
  std::string amc_path;
  std::string format;  // bvh | amc | csv; empty: from --out's extension
  std::string mode = "raw";
  std::optional<double> tolerance;
  std::optional<std::string> loop;
  std::optional<int> cycles;
  std::optional<double> seconds;
  std::optional<double> rate;
  std::string target_path;
  BodyScaleFlags scale;
  double fps = 120.0;
  std::string out_path;
  std::string out_asf_path;
  bool json = false;
  bool quiet = false;
};

motion::SampleMode parse_mode(const std::string& mode) {
  if (mode == "fit") return motion::SampleMode::fit;
  if (mode == "loop") return motion::SampleMode::loop;
  return motion::SampleMode::raw;
}

motion::ExportTiming export_timing(const ExportOptions& options) {
  return {.mode = parse_mode(options.mode),
          .cycles = options.cycles,
          .seconds = options.seconds,
          .rate = options.rate};
}

motion::ExportOutputs check_options(const ExportOptions& options) {
  const motion::ExportOutputs outputs = subcommand::invalid_argument_as_usage("", [&] {
    return motion::resolve_export_outputs(options.format, options.out_path, options.out_asf_path);
  });
  subcommand::invalid_argument_as_usage(
      "", [&] { motion::check_export_timing(export_timing(options)); });
  options.scale.check();
  if (options.mode != "loop" && options.loop)
    throw UsageError("--loop applies to --mode loop only");
  if (options.mode == "raw" && options.tolerance)
    throw UsageError("--tolerance applies to --mode fit and loop only");
  return outputs;
}

// Never overwrite an input: --out FILE.amc next to its own SKEL would replace it by default.
void refuse_overwriting_inputs(const ExportOptions& options, const motion::ExportOutputs& outputs) {
  for (const std::string& input : {options.asf_path, options.amc_path, options.target_path}) {
    if (input.empty()) continue;
    for (const std::filesystem::path& output : outputs.files()) {
      std::error_code error;
      if (std::filesystem::equivalent(input, output, error))
        throw UsageError(
            "refusing to overwrite the input " + input + " with an output (" + output.string() +
            "); choose another --out" +
            (output == std::filesystem::path(options.out_path) ? "" : " or --out-asf"));
    }
  }
}

motion::Clip retargeted_clip(const ExportOptions& options, const LoadedMotion& loaded,
                             ProgressLine& progress) {
  const LoadedSkeleton target = options.target_path.empty()
                                    ? body_scaled_skeleton(loaded.clip, options.scale)
                                    : load_skeleton(options.target_path);
  return retarget_loaded_clip(loaded, target, loaded.clip.raw.fps(), true, false,
                              progress.callback())
      .clip;
}

// The clip the server would play: loaded, retargeted if asked, with the mode's form added.
motion::Clip build_clip(const ExportOptions& options, ProgressLine& progress) {
  LoadedMotion loaded = load_motion(options.asf_path, options.amc_path, options.fps);
  const bool retarget = !options.target_path.empty() || options.scale.any();
  motion::Clip clip =
      retarget ? retargeted_clip(options, loaded, progress) : std::move(loaded.clip);
  if (options.mode == "fit")
    add_fit(clip, options.tolerance.value_or(kDefaultFitTolerance), progress.callback());
  if (options.mode == "loop")
    add_loop(clip, parse_loop_request(options.loop.value_or("auto")),
             loop_settings(clip.skeleton, options.tolerance), progress.callback(),
             retarget ? &loaded.clip : nullptr);  // moved from only when not retargeted
  progress.finish();
  if (clip.loop) print_loop_warning(clip.origin.motion_file, clip.loop->report());
  return clip;
}

motion::ExportPlan plan_frames(const ExportOptions& options, const motion::Clip& clip) {
  const motion::ExportClip offered{.duration = clip.raw.duration(),
                                   .fps = clip.raw.fps(),
                                   .loop_period = clip.loop ? clip.loop->period() : 0.0,
                                   .bone_count = clip.skeleton.bone_count()};
  return subcommand::invalid_argument_as_usage(
      "", [&] { return motion::plan_export(export_timing(options), offered); });
}

// The clip's dof values (AMC layout and units) at the plan's times: what mocapd answers a
// dof_values QUERY with, so `mocapctl export` writes the same files from a server.
motion::ExportedFrames sample_frames(const motion::Clip& clip, const motion::ExportPlan& plan) {
  const std::size_t channels = clip.skeleton.channel_count();
  std::vector<double> values(plan.frames * channels);
  motion::ClipSampler sampler(clip, plan.mode, motion::SampleKind::dof_values, false);
  for (std::size_t f = 0; f < plan.frames; ++f)
    sampler.sample(plan.frame_time(f),
                   {.channels = std::span(values).subspan(f * channels, channels)});
  return motion::make_exported_frames(clip.asf, clip.raw.angle_unit(), std::move(values), plan,
                                      "mocap export", clip.origin.motion_file);
}

void print_summary(const ExportOptions& options, const motion::ExportOutputs& outputs,
                   const motion::ExportPlan& plan, const motion::Clip& clip) {
  if (!options.json) {
    std::cout << motion::export_summary(outputs, plan) << '\n';
    return;
  }
  JsonWriter json;
  json.begin_object();
  json.key("out").value(outputs.out.string());
  if (!outputs.out_asf.empty()) json.key("out_asf").value(outputs.out_asf.string());
  json.key("format").value(motion::export_format_name(outputs.format));
  json.key("mode").value(options.mode);
  json.key("frames").value(static_cast<std::uint64_t>(plan.frames));
  json.key("rate").value(plan.rate);
  json.key("frame_time").value(1.0 / plan.rate);
  json.key("duration").value(plan.duration);
  json.key("bones").value(static_cast<std::uint64_t>(clip.skeleton.bone_count()));
  if (clip.loop && plan.mode == motion::SampleMode::loop) {
    json.key("period").value(clip.loop->period());
    json.key("cycles").value(plan.duration / clip.loop->period());
    json.key("stride").value(clip.loop->report().stride);
  }
  json.end_object();
  std::cout << json.str() << '\n';
}

int run_export(const ExportOptions& options) {
  const motion::ExportOutputs outputs = check_options(options);
  refuse_overwriting_inputs(options, outputs);

  ProgressLine progress(options.quiet);
  const motion::Clip clip = build_clip(options, progress);
  const motion::ExportPlan plan = plan_frames(options, clip);
  subcommand::invalid_argument_as_usage(clip.origin.skeleton_file, [&] {
    motion::write_export(sample_frames(clip, plan), outputs, write_file);
  });
  print_summary(options, outputs, plan, clip);
  return kExitOk;
}

}  // namespace

Command add_export_command(CLI::App& parent) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* app = parent.add_subcommand(
      "export",
      "Write what the server would play (raw, fitted, N loop cycles, retargeted) as BVH, "
      "ASF/AMC or CSV");
  add_clip_files(*app, options->asf_path, options->amc_path);
  app->add_option("--format", options->format,
                  "bvh = BioVision Hierarchy (Blender, most tools); amc = AMC for its ASF, "
                  "written next to it (see --out-asf); csv = per frame the channels, the root "
                  "and every bone tip. Default: from --out's extension")
      ->check(CLI::IsMember({"bvh", "amc", "csv"}));
  app->add_option(
         "--mode", options->mode,
         "raw = the frames; fit = the B-spline fit (--tolerance U, default 0.01); loop "
         "= the travelling loop of --loop A:B|auto|auto-any (default auto), its root moving on")
      ->check(CLI::IsMember({"raw", "fit", "loop"}))
      ->capture_default_str();
  app->add_option("--tolerance", options->tolerance,
                  "fit: largest world distance from the raw pose (ASF length units); loop: curve "
                  "fit tolerance (see `mocap loop --help`)");
  app->add_option(
      "--loop", options->loop,
      "loop: cycle window A:B (0-based frames), 'auto' (holding the action) or 'auto-any'");
  auto* cycles = app->add_option("--cycles", options->cycles, "loop: this many cycles (default 1)");
  app->add_option("--seconds", options->seconds, "loop: this many seconds instead of --cycles")
      ->excludes(cycles);
  app->add_option("--rate", options->rate,
                  "Frames per second written: frame i is the pose at i / rate (default: the "
                  "clip's frame rate)");
  auto* to = app->add_option("--to", options->target_path,
                             "Retarget onto this skeleton (ASF or BVH: the same bones, other "
                             "lengths) first, as `mocap retarget`");
  add_body_scale_options(*app, options->scale, to);
  add_fps_option(*app, options->fps);
  app->add_option("--out", options->out_path, "The file to write")->required();
  app->add_option("--out-asf", options->out_asf_path,
                  "amc: where the ASF goes (default: --out with the extension .asf); an input "
                  "file is never overwritten");
  add_json_flag(*app, options->json,
                "Print JSON: out, format, mode, frames, rate, frame_time, duration (loop: "
                "period, cycles, stride)");
  add_quiet_flag(*app, options->quiet);
  return {app, [options] { return run_export(*options); }};
}

}  // namespace mocap::cli
