// `mocap export SKEL [MOTION] --format bvh|amc|csv [--mode raw|fit|loop] --out FILE`: write what
// the server would play (the raw frames, the fitted clip, N cycles of the travelling loop, a
// retargeted clip) as a BVH file, as AMC against its ASF, or as CSV. docs/export.md.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "channel_names.hpp"
#include "clip_building.hpp"
#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/bvh_writer.hpp"
#include "mocap/motion/clip_sampler.hpp"
#include "output_file.hpp"
#include "progress_line.hpp"
#include "retarget_clip.hpp"

namespace mocap::cli {

namespace {

// Poses held in memory at once (frames x bones): about 1.3 GB of local poses.
constexpr double kMaxExportPoses = 2e7;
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
  std::optional<double> leg_scale;
  double fps = 120.0;
  std::string out_path;
  std::string out_asf_path;
  bool json = false;
  bool quiet = false;
};

// What was sampled: the clip in its mode at times i / rate.
struct ExportPlan {
  motion::SampleMode mode = motion::SampleMode::raw;
  double rate = 0.0;
  std::size_t frames = 0;
  double duration = 0.0;
};

std::string lower_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::string resolve_format(const ExportOptions& options) {
  if (!options.format.empty()) return options.format;
  const std::string extension = lower_extension(options.out_path);
  if (extension == ".bvh" || extension == ".amc" || extension == ".csv") return extension.substr(1);
  throw UsageError("--format: not given, and --out " + options.out_path +
                   " does not end in .bvh, .amc or .csv");
}

motion::SampleMode parse_mode(const std::string& mode) {
  if (mode == "fit") return motion::SampleMode::fit;
  if (mode == "loop") return motion::SampleMode::loop;
  return motion::SampleMode::raw;
}

void check_options(const ExportOptions& options, const std::string& format) {
  const bool loop = options.mode == "loop";
  if (!loop && (options.cycles || options.seconds))
    throw UsageError("--cycles and --seconds apply to --mode loop only");
  if (!loop && options.loop) throw UsageError("--loop applies to --mode loop only");
  if (options.mode == "raw" && options.tolerance)
    throw UsageError("--tolerance applies to --mode fit and loop only");
  if (options.cycles && *options.cycles < 1)
    throw UsageError("--cycles must be a whole number >= 1, got " +
                     std::to_string(*options.cycles));
  if (options.seconds && (!std::isfinite(*options.seconds) || *options.seconds < 0.0))
    throw UsageError("--seconds must be a finite duration >= 0, got " +
                     format_double(*options.seconds));
  if (options.rate &&
      (!std::isfinite(*options.rate) || *options.rate <= 0.0 || *options.rate > 100000.0))
    throw UsageError("--rate must be a positive rate (at most 100000 Hz), got " +
                     format_double(*options.rate));
  if (!options.out_asf_path.empty() && format != "amc")
    throw UsageError("--out-asf applies to --format amc only");
}

std::filesystem::path asf_output_path(const ExportOptions& options) {
  if (!options.out_asf_path.empty()) return options.out_asf_path;
  return std::filesystem::path(options.out_path).replace_extension(".asf");
}

// Never overwrite an input: --out FILE.amc next to its own SKEL would replace it by default.
void refuse_overwriting_inputs(const ExportOptions& options,
                               const std::vector<std::filesystem::path>& outputs) {
  for (const std::string& input : {options.asf_path, options.amc_path, options.target_path}) {
    if (input.empty()) continue;
    for (const std::filesystem::path& output : outputs) {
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
                                    ? leg_scaled_skeleton(loaded.clip, *options.leg_scale)
                                    : load_skeleton(options.target_path);
  return retarget_loaded_clip(loaded, target, loaded.clip.raw.fps(), true, false,
                              progress.callback())
      .clip;
}

// The clip the server would play: loaded, retargeted if asked, with the mode's form added.
motion::Clip build_clip(const ExportOptions& options, ProgressLine& progress) {
  LoadedMotion loaded = load_motion(options.asf_path, options.amc_path, options.fps);
  const bool retarget = !options.target_path.empty() || options.leg_scale;
  motion::Clip clip =
      retarget ? retargeted_clip(options, loaded, progress) : std::move(loaded.clip);
  if (options.mode == "fit")
    add_fit(clip, options.tolerance.value_or(kDefaultFitTolerance), progress.callback());
  if (options.mode == "loop")
    add_loop(clip, parse_loop_request(options.loop.value_or("auto")),
             loop_settings(clip.skeleton, options.tolerance), progress.callback());
  progress.finish();
  return clip;
}

ExportPlan plan_frames(const ExportOptions& options, const motion::Clip& clip) {
  ExportPlan plan;
  plan.mode = parse_mode(options.mode);
  plan.rate = options.rate.value_or(clip.raw.fps());
  if (plan.mode == motion::SampleMode::loop)
    plan.duration = options.seconds.value_or(options.cycles.value_or(1) * clip.loop->period());
  else
    plan.duration = clip.raw.duration();
  // The small allowance keeps the last frame of a clip sampled at its own rate, whose
  // (n - 1) / fps * fps may round just below n - 1.
  const double frames = std::floor(plan.duration * plan.rate + 1e-9) + 1.0;
  const double poses = frames * static_cast<double>(clip.skeleton.bone_count());
  if (poses > kMaxExportPoses)
    throw UsageError("export of " + format_double(plan.duration) + " s at " +
                     format_double(plan.rate) + " Hz is " + format_double(frames) + " frames of " +
                     std::to_string(clip.skeleton.bone_count()) + " bones; at most " +
                     format_double(kMaxExportPoses) +
                     " poses are written at once (lower --rate, --seconds or --cycles)");
  plan.frames = static_cast<std::size_t>(frames);
  return plan;
}

double frame_time(const ExportPlan& plan, std::size_t frame) {
  return static_cast<double>(frame) / plan.rate;
}

std::vector<motion::LocalPose> sample_local(const motion::Clip& clip, const ExportPlan& plan) {
  const std::size_t bones = clip.skeleton.bone_count();
  std::vector<motion::LocalPose> poses(plan.frames * bones);
  motion::ClipSampler sampler(clip, plan.mode, motion::SampleKind::local_rotations, false);
  for (std::size_t f = 0; f < plan.frames; ++f)
    sampler.sample(frame_time(plan, f), {.local = std::span(poses).subspan(f * bones, bones)});
  return poses;
}

std::vector<double> sample_channels(const motion::Clip& clip, const ExportPlan& plan) {
  const std::size_t channels = clip.skeleton.channel_count();
  std::vector<double> values(plan.frames * channels);
  motion::ClipSampler sampler(clip, plan.mode, motion::SampleKind::dof_values, false);
  for (std::size_t f = 0; f < plan.frames; ++f)
    sampler.sample(frame_time(plan, f),
                   {.channels = std::span(values).subspan(f * channels, channels)});
  return values;
}

std::string bvh_text(const motion::Clip& clip, const ExportPlan& plan) {
  try {
    return motion::write_bvh(clip.skeleton, sample_local(clip, plan), 1.0 / plan.rate);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.origin.skeleton_file + ": cannot write BVH: " + e.what());
  }
}

motion::AmcMotion exported_motion(const motion::Clip& clip, const ExportPlan& plan,
                                  const ExportOptions& options) {
  motion::AmcMotion amc;
  amc.header_comment = "exported by mocap export: " + options.mode + " mode of " +
                       clip.origin.motion_file + ", " + format_double(plan.rate) + " Hz";
  amc.angle = clip.raw.angle_unit();
  amc.frame_count = plan.frames;
  amc.channels_per_frame = clip.skeleton.channel_count();
  const auto offsets = clip.skeleton.channel_offsets();
  amc.channel_offset.assign(offsets.begin(), offsets.end());
  amc.values = sample_channels(clip, plan);
  return amc;
}

// An ASF root is always "root" (AMC frames name it so); a BVH root has its own name.
motion::AsfSkeleton asf_for_writing(const motion::Clip& clip) {
  motion::AsfSkeleton asf = clip.asf;
  if (asf.bones.empty() || asf.bones[0].name == "root") return asf;
  if (asf.find_bone("root") >= 0)
    throw UsageError(clip.origin.skeleton_file + ": cannot write ASF/AMC: the root joint '" +
                     asf.bones[0].name +
                     "' becomes the ASF root \"root\", but another bone has that name");
  asf.bones[0].name = "root";
  return asf;
}

void write_amc_and_asf(const motion::Clip& clip, const ExportPlan& plan,
                       const ExportOptions& options) {
  const motion::AsfSkeleton asf = asf_for_writing(clip);
  std::string amc_text, asf_text;
  try {
    amc_text = motion::write_amc(exported_motion(clip, plan, options), asf);
    asf_text = motion::write_asf(asf);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.origin.skeleton_file + ": cannot write ASF/AMC: " + e.what());
  }
  write_file(asf_output_path(options), [&](std::ostream& out) { out << asf_text; });
  write_file(options.out_path, [&](std::ostream& out) { out << amc_text; });
}

// frame, time, every channel (AMC layout and units), then the root and every bone tip in the
// world: one row per exported frame.
void write_csv(const motion::Clip& clip, const ExportPlan& plan, const std::string& path) {
  const motion::Skeleton& skeleton = clip.skeleton;
  const std::size_t bones = skeleton.bone_count();
  const std::size_t channels = skeleton.channel_count();
  const std::vector<double> values = sample_channels(clip, plan);
  const std::vector<motion::LocalPose> local = sample_local(clip, plan);
  std::vector<motion::WorldPose> world(bones);
  write_file(path, [&](std::ostream& out) {
    std::string row = "frame,time";
    for (const ChannelName& name : channel_names(skeleton)) row += "," + name.label();
    row += ",root.x,root.y,root.z";
    for (std::size_t b = 0; b < bones; ++b)
      for (const char* axis : {".tip.x", ".tip.y", ".tip.z"})
        row += "," + skeleton.bone_name(b) + axis;
    out << row << '\n';
    for (std::size_t f = 0; f < plan.frames; ++f) {
      motion::LocalToWorldJob{&skeleton, std::span(local).subspan(f * bones, bones), world}.Run();
      row = std::to_string(f) + "," + format_double(frame_time(plan, f));
      for (std::size_t c = 0; c < channels; ++c)
        row += "," + format_double(values[f * channels + c]);
      for (int axis = 0; axis < 3; ++axis) row += "," + format_double(world[0].origin[axis]);
      for (const motion::WorldPose& pose : world)
        for (int axis = 0; axis < 3; ++axis) row += "," + format_double(pose.tip[axis]);
      out << row << '\n';
    }
  });
}

void print_summary(const ExportOptions& options, const std::string& format, const ExportPlan& plan,
                   const motion::Clip& clip) {
  const std::string asf_out = format == "amc" ? asf_output_path(options).string() : "";
  if (!options.json) {
    std::cout << "wrote " << options.out_path << (asf_out.empty() ? "" : " and " + asf_out) << ": "
              << plan.frames << " frames at " << format_double(plan.rate) << " Hz ("
              << format_double(plan.duration) << " s, " << options.mode << " mode)\n";
    return;
  }
  JsonWriter json;
  json.begin_object();
  json.key("out").value(options.out_path);
  if (!asf_out.empty()) json.key("out_asf").value(asf_out);
  json.key("format").value(format);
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
  const std::string format = resolve_format(options);
  check_options(options, format);
  std::vector<std::filesystem::path> outputs{options.out_path};
  if (format == "amc") outputs.push_back(asf_output_path(options));
  refuse_overwriting_inputs(options, outputs);

  ProgressLine progress(options.quiet);
  const motion::Clip clip = build_clip(options, progress);
  const ExportPlan plan = plan_frames(options, clip);
  if (format == "bvh") {
    const std::string text = bvh_text(clip, plan);
    write_file(options.out_path, [&](std::ostream& out) { out << text; });
  } else if (format == "amc") {
    write_amc_and_asf(clip, plan, options);
  } else {
    write_csv(clip, plan, options.out_path);
  }
  print_summary(options, format, plan, clip);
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
  app->add_option("--mode", options->mode,
                  "raw = the frames; fit = the B-spline fit (--tolerance U, default 0.01); loop "
                  "= the travelling loop of --loop A:B|auto (default auto), its root moving on")
      ->check(CLI::IsMember({"raw", "fit", "loop"}))
      ->capture_default_str();
  app->add_option("--tolerance", options->tolerance,
                  "fit: largest world distance from the raw pose (ASF length units); loop: curve "
                  "fit tolerance (see `mocap loop --help`)");
  app->add_option("--loop", options->loop, "loop: cycle window A:B (0-based frames) or 'auto'");
  auto* cycles = app->add_option("--cycles", options->cycles, "loop: this many cycles (default 1)");
  app->add_option("--seconds", options->seconds, "loop: this many seconds instead of --cycles")
      ->excludes(cycles);
  app->add_option("--rate", options->rate,
                  "Frames per second written: frame i is the pose at i / rate (default: the "
                  "clip's frame rate)");
  auto* to = app->add_option("--to", options->target_path,
                             "Retarget onto this skeleton (ASF or BVH: the same bones, other "
                             "lengths) first, as `mocap retarget`");
  app->add_option("--leg-scale", options->leg_scale,
                  "Retarget onto the source skeleton with femurs and tibias scaled by F")
      ->excludes(to);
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
