// `mocap loop SKEL.asf MOTION.amc --loop A:B|auto [--json]`: build a seamless travelling loop
// from one cycle of a clip and report its window, stride, turn and seam jumps.

#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "clip_building.hpp"
#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "progress_line.hpp"

namespace mocap::cli {

namespace {

struct LoopOptions {
  std::string asf_path;
  std::string amc_path;
  std::string loop;
  std::optional<double> tolerance;
  double fps = 120.0;
  bool json = false;
  bool quiet = false;
};

// One of the three SeamJump columns (loop, raw median, naive cut) as {"position", ...}.
template <typename Pick>
void write_seam(JsonWriter& json, const motion::LoopReport& report, Pick pick) {
  json.begin_object();
  json.key("position").value(pick(report.position));
  json.key("velocity").value(pick(report.velocity));
  json.key("acceleration").value(pick(report.acceleration));
  json.end_object();
}

void print_json(const motion::LoopReport& report) {
  JsonWriter json;
  json.begin_object();
  json.key("start_frame").value(static_cast<std::uint64_t>(report.start_frame));
  json.key("end_frame").value(static_cast<std::uint64_t>(report.end_frame));
  json.key("period_s").value(report.period_s);
  json.key("stride").value(report.stride);
  json.key("yaw_per_cycle_deg").value(report.yaw_per_cycle_deg);
  json.key("score").value(report.score);
  json.key("seam");
  write_seam(json, report, [](const motion::SeamJump& jump) { return jump.loop; });
  json.key("seam_raw_median");
  write_seam(json, report, [](const motion::SeamJump& jump) { return jump.raw_median; });
  json.key("seam_naive_cut");
  write_seam(json, report, [](const motion::SeamJump& jump) { return jump.naive_cut; });
  // Beyond the documented contract: what the seam cross-fade absorbs and over how long.
  json.key("seam_heading_yaw_deg").value(report.seam_heading_yaw_deg);
  json.key("seam_blend_s").begin_array();
  json.value(report.seam_blend_before_s).value(report.seam_blend_after_s);
  json.end_array();
  // The clip's action (docs/looping.md "Action-aware windows"): [first, last] frames, or null
  // when it was not looked for (auto-any) or none was found; the warning, or null.
  json.key("action");
  if (report.has_action) {
    json.begin_array();
    json.value(static_cast<std::uint64_t>(report.action_first))
        .value(static_cast<std::uint64_t>(report.action_last));
    json.end_array();
  } else {
    json.null();
  }
  json.key("warning");
  if (report.warning.empty())
    json.null();
  else
    json.value(report.warning);
  json.key("note");
  if (report.note.empty())
    json.null();
  else
    json.value(report.note);
  json.key("seam_ratio").value(report.seam_ratio);
  // A cycle closed through a synthesised transition (loop_transition.hpp), or null.
  json.key("transition");
  const motion::LoopTransitionReport& t = report.transition;
  if (t.synthesized) {
    json.begin_object();
    json.key("kept").begin_array();
    json.value(static_cast<std::uint64_t>(t.kept_first))
        .value(static_cast<std::uint64_t>(t.kept_last));
    json.end_array();
    json.key("seconds").value(t.seconds);
    json.key("start_s").value(t.start_s);
    json.key("long").value(t.long_transition);
    json.key("pivot_slide").value(t.pivot_slide);
    json.key("stepped").value(t.stepped);
    json.key("step_length").value(t.step_length);
    json.end_object();
  } else {
    json.null();
  }
  json.end_object();
  std::cout << json.str() << '\n';
}

void print_text(const LoopOptions& options, const motion::LoopReport& report) {
  std::ostringstream out;
  const auto jump_row = [&out](const char* name, const motion::SeamJump& jump, const char* unit) {
    out << "  " << name << ": loop " << format_double(jump.loop) << ", raw median "
        << format_double(jump.raw_median) << ", naive cut " << format_double(jump.naive_cut) << ' '
        << unit << '\n';
  };
  out << "loop " << options.amc_path << ": frames " << report.start_frame << ".."
      << report.end_frame << ", period " << format_double(report.period_s) << " s, score "
      << format_double(report.score) << '\n'
      << "stride per cycle: " << format_double(report.stride.x) << ' '
      << format_double(report.stride.y) << ' ' << format_double(report.stride.z)
      << " units, yaw per cycle " << format_double(report.yaw_per_cycle_deg) << " deg"
      << (report.turning ? " (walks a circle)" : "") << " (heading at B - A "
      << format_double(report.seam_heading_yaw_deg) << " deg)\n"
      << "seam: "
      << (report.seam_crossfade
              ? "cross-faded " + format_double(report.seam_blend_before_s) + " s before, " +
                    format_double(report.seam_blend_after_s) + " s after"
              : std::string("mismatch spread over the cycle"))
      << '\n'
      << "action: "
      << (report.has_action ? "frames " + std::to_string(report.action_first) + ".." +
                                  std::to_string(report.action_last)
                            : std::string("not looked for or none found"))
      << '\n'
      << (report.note.empty() ? std::string() : "note: " + report.note + '\n')
      << (report.transition.synthesized
              ? "transition: synthesised, " + format_double(report.transition.seconds) +
                    " s from " + format_double(report.transition.start_s) + " s into the cycle" +
                    (report.transition.long_transition ? " (long)" : "") + ", planted foot slide " +
                    format_double(report.transition.pivot_slide) + " units\n"
              : std::string())
      << "seam ratio (largest seam jump / the clip's median): " << format_double(report.seam_ratio)
      << '\n'
      << "control points: " << report.control_points << '\n'
      << "seam jumps (max over root and bone tips):\n";
  jump_row("position", report.position, "units");
  jump_row("velocity", report.velocity, "units/s");
  jump_row("acceleration", report.acceleration, "units/s^2");
  std::cout << out.str();
}

int run_loop(const LoopOptions& options) {
  const LoopRequest request = parse_loop_request(options.loop);
  const motion::Clip clip = load_clip(options.asf_path, options.amc_path, options.fps);
  ProgressLine progress(options.quiet);
  const motion::LoopClip loop = build_loaded_loop(
      clip, request, loop_settings(clip.skeleton, options.tolerance), progress.callback());
  progress.finish();
  print_loop_warning(options.amc_path, loop.report());
  if (options.json) {
    print_json(loop.report());
  } else {
    print_text(options, loop.report());
  }
  return kExitOk;
}

}  // namespace

Command add_loop_command(CLI::App& parent) {
  auto options = std::make_shared<LoopOptions>();
  CLI::App* app = parent.add_subcommand(
      "loop", "Build a seamless travelling loop from one cycle of a clip; report its seam");
  add_clip_files(*app, options->asf_path, options->amc_path);
  app->add_option("--loop", options->loop,
                  "Cycle window A:B (0-based frames, B the pose that should equal A), 'auto' "
                  "for the best window holding the clip's action, or 'auto-any' for the "
                  "best-scoring window of all")
      ->required();
  app->add_option("--tolerance", options->tolerance,
                  "Curve fit tolerance: translations in units, angles U / (longest root-to-tip "
                  "chain) radians (default: 0.002 units, 0.05 deg)");
  add_fps_option(*app, options->fps);
  add_json_flag(*app, options->json);
  add_quiet_flag(*app, options->quiet);
  return {app, [options] { return run_loop(*options); }};
}

}  // namespace mocap::cli
