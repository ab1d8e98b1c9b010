// `mocap fk SKEL.asf MOTION.amc [--frames 0,10,20] --json`: world positions of the root and
// every bone tip at chosen AMC frames, in the layout of the shared reference files.

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "number_list.hpp"
#include "pose_evaluator.hpp"
#include "pose_json.hpp"

namespace mocap::cli {

namespace {

struct FkOptions {
  std::string asf_path;
  std::string amc_path;
  std::string frames;  // empty: every frame
  bool json = false;
};

std::vector<std::size_t> selected_frames(const FkOptions& options, std::size_t frame_count) {
  std::vector<std::size_t> frames;
  if (options.frames.empty()) {
    for (std::size_t f = 0; f < frame_count; ++f) frames.push_back(f);
    return frames;
  }
  frames = parse_index_list(options.frames, "--frames");
  for (const std::size_t f : frames)
    if (f >= frame_count)
      throw UsageError("--frames: frame " + std::to_string(f) + " is out of range: " +
                       (options.amc_path.empty() ? options.asf_path : options.amc_path) + " has " +
                       std::to_string(frame_count) + " frames (0-based indices 0.." +
                       std::to_string(frame_count - 1) + ")");
  return frames;
}

int run_fk(const FkOptions& options) {
  const motion::Clip clip = load_clip(options.asf_path, options.amc_path, 120.0);
  const motion::AsfSkeleton& asf = clip.asf;
  const std::vector<std::size_t> frames = selected_frames(options, clip.raw.frame_count());
  const std::vector<int> tips = breadth_first_bones(asf);
  PoseEvaluator evaluator(clip.skeleton);

  if (options.json) {
    JsonWriter json;
    json.begin_object();
    write_bone_names(json, asf);
    json.key("frames").begin_array();
    for (const std::size_t f : frames) {
      json.begin_object();
      json.key("frame").value(static_cast<std::uint64_t>(f));
      write_root_and_tips(
          json, asf, tips,
          evaluator.from_channels(clip.raw.frame_channels(f), clip.raw.angle_unit()));
      json.end_object();
    }
    json.end_array();
    json.end_object();
    std::cout << json.str() << '\n';
    return kExitOk;
  }

  std::string out;
  for (const std::size_t f : frames) {
    out +=
        "frame " + std::to_string(f) + "\n" +
        root_and_tips_text(
            asf, tips, evaluator.from_channels(clip.raw.frame_channels(f), clip.raw.angle_unit()));
  }
  std::cout << out;
  return kExitOk;
}

}  // namespace

Command add_fk_command(CLI::App& parent) {
  auto options = std::make_shared<FkOptions>();
  CLI::App* app = parent.add_subcommand(
      "fk", "Forward kinematics: root and bone-tip world positions at AMC frames");
  add_clip_files(*app, options->asf_path, options->amc_path);
  app->add_option("--frames", options->frames,
                  "Comma-separated 0-based frame indices (default: every frame)");
  add_json_flag(*app, options->json, "Print JSON in the layout of the reference *.fk.json files");
  return {app, [options] { return run_fk(*options); }};
}

}  // namespace mocap::cli
