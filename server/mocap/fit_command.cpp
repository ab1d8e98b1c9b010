// `mocap fit SKEL.asf MOTION.amc --tolerance U [--json]`: fit every channel with a B-spline
// within a world-space bound and report what it costs.

#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "channel_names.hpp"
#include "clip_building.hpp"
#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "multilevel_cli.hpp"
#include "progress_line.hpp"

namespace mocap::cli {

namespace {

struct FitOptions {
  std::string asf_path;
  std::string amc_path;
  double tolerance = 0.0;
  double fps = 120.0;
  bool json = false;
  bool multilevel = false;
  bool quiet = false;
};

void print_json(const motion::FitReport& report, const std::vector<ChannelName>& names,
                const motion::MultilevelClip* multilevel) {
  JsonWriter json;
  json.begin_object();
  json.key("tolerance").value(report.tolerance);
  json.key("max_error").value(report.max_tip_error);
  json.key("rms_error").value(report.rms_tip_error);
  json.key("control_points").value(static_cast<std::uint64_t>(report.control_points));
  json.key("raw_values").value(static_cast<std::uint64_t>(report.raw_values));
  json.key("bytes").value(static_cast<std::uint64_t>(report.bytes));
  json.key("raw_bytes").value(static_cast<std::uint64_t>(report.raw_bytes));
  json.key("channels").begin_array();
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    json.begin_object();
    json.key("bone").value(names[c].bone);
    json.key("dof").value(names[c].dof);
    json.key("control_points").value(static_cast<std::uint64_t>(report.channels[c].control_points));
    json.key("max_error").value(report.channels[c].max_error);
    if (multilevel != nullptr)
      json.key("levels").value(static_cast<std::uint64_t>(multilevel->report().channels[c].levels));
    json.end_object();
  }
  json.end_array();
  if (multilevel != nullptr) write_multilevel_summary(json, *multilevel);
  json.end_object();
  std::cout << json.str() << '\n';
}

void print_text(const FitOptions& options, const motion::FitReport& report,
                const std::vector<ChannelName>& names, const motion::MultilevelClip* multilevel) {
  std::ostringstream out;
  const auto ratio = [](std::size_t a, std::size_t b) {
    return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b);
  };
  out << "fit " << options.amc_path << ": " << report.frame_count << " frames, "
      << report.channel_count << " channels, tolerance " << format_double(report.tolerance)
      << " units\n"
      << "world error: max " << format_double(report.max_tip_error) << ", rms "
      << format_double(report.rms_tip_error) << " (root and every bone tip, every frame)\n"
      << "control points: " << report.control_points << " for " << report.raw_values
      << " raw values (" << std::fixed << std::setprecision(3)
      << ratio(report.control_points, report.raw_values) << " per value)\n"
      << "bytes: " << report.bytes << " vs " << report.raw_bytes << " raw float32 ("
      << ratio(report.bytes, report.raw_bytes) << "x)\n";
  out << std::defaultfloat << "  " << std::left << std::setw(12) << "bone" << std::setw(5) << "dof"
      << std::right << std::setw(8) << "points" << std::setw(14) << "max error"
      << (multilevel != nullptr ? "  levels" : "") << '\n';
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    const motion::ChannelFitReport& channel = report.channels[c];
    out << "  " << std::left << std::setw(12) << names[c].bone << std::setw(5) << names[c].dof
        << std::right << std::setw(8) << channel.control_points << std::setw(14)
        << std::setprecision(6) << channel.max_error;
    if (multilevel != nullptr) out << std::setw(8) << multilevel->report().channels[c].levels;
    out << (channel.interpolated ? "  (interpolated)" : "") << '\n';
  }
  if (multilevel != nullptr) print_multilevel_text(out, *multilevel);
  std::cout << out.str();
}

int run_fit(const FitOptions& options) {
  const motion::Clip clip = load_clip(options.asf_path, options.amc_path, options.fps);
  ProgressLine progress(options.quiet);
  const motion::ProgressCallback report = progress.callback();
  const motion::FittedClip fitted = fit_loaded_clip(clip, options.tolerance, report);
  const std::vector<ChannelName> names = channel_names(fitted.skeleton());
  std::optional<motion::MultilevelClip> multilevel;
  if (options.multilevel) {
    if (report) report({"fit: multilevel B-splines", 0, 0, 0});
    multilevel.emplace(fit_loaded_multilevel(clip, options.tolerance));
  }
  progress.finish();
  const motion::MultilevelClip* levels = multilevel ? &*multilevel : nullptr;
  if (options.json) {
    print_json(fitted.report(), names, levels);
  } else {
    print_text(options, fitted.report(), names, levels);
  }
  return kExitOk;
}

}  // namespace

Command add_fit_command(CLI::App& parent) {
  auto options = std::make_shared<FitOptions>();
  CLI::App* app = parent.add_subcommand(
      "fit", "Fit B-splines to every channel within a world-space tolerance; report the cost");
  add_clip_files(*app, options->asf_path, options->amc_path);
  app->add_option("--tolerance", options->tolerance,
                  "Largest world distance (ASF length units) of any bone tip or the root from "
                  "the raw pose, at every frame")
      ->required();
  add_fps_option(*app, options->fps);
  add_json_flag(*app, options->json, "Print JSON instead of a table");
  app->add_flag("--multilevel", options->multilevel,
                "Also fit multilevel B-splines to the same world bound and report the levels "
                "each channel and joint needed");
  add_quiet_flag(*app, options->quiet);
  return {app, [options] { return run_fit(*options); }};
}

}  // namespace mocap::cli
