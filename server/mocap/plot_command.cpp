// `mocap plot SKEL.asf MOTION.amc --out DIR`: CSVs of the fitted and looped clip plus a gnuplot
// script, rendered to PNGs when gnuplot is installed.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "channel_names.hpp"
#include "clip_building.hpp"
#include "clip_loading.hpp"
#include "command.hpp"
#include "external_tool.hpp"
#include "json_writer.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/clip_csv.hpp"
#include "mocap/motion/clip_sampler.hpp"
#include "mocap/motion/loop_action.hpp"
#include "mocap/motion/pose.hpp"
#include "multilevel_plot.hpp"
#include "output_file.hpp"
#include "plot_script.hpp"

namespace mocap::cli {

namespace {

namespace fs = std::filesystem;

struct PlotOptions {
  std::string asf_path;
  std::string amc_path;
  std::string out_dir;
  double tolerance = 0.01;
  std::string loop = "auto";
  std::string channels;  // empty: the channels that move most
  int cycles = 6;
  double fps = 120.0;
  bool multilevel = false;
};

constexpr std::size_t kDefaultChannelCount = 4;
constexpr int kMaxCycles = 1000;
constexpr int kSeamCycle = 3;  // the close-up shows the seam between cycles 3 and 4
constexpr double kSeamHalfWidthSeconds = 0.25;

std::string channel_unit(motion::Dof dof, motion::AngleUnit unit) {
  if (!motion::is_angle(dof)) return "units";
  return unit == motion::AngleUnit::degrees ? "deg" : "rad";
}

// Non-root channels with the largest range over the clip (angles unwrapped), channel order.
std::vector<std::size_t> most_moving_channels(const motion::Clip& clip) {
  const motion::Skeleton& skeleton = clip.skeleton;
  const motion::RawClip& raw = clip.raw;
  std::vector<std::pair<double, std::size_t>> ranges;
  for (std::size_t c = 0; c < skeleton.channel_count(); ++c) {
    if (c < skeleton.bone(0).channel_count) continue;  // root channels come first
    std::vector<double> values(raw.frame_count());
    for (std::size_t f = 0; f < raw.frame_count(); ++f) values[f] = raw.frame_channels(f)[c];
    if (motion::is_angle(skeleton.channel_dofs()[c]))
      motion::unwrap_angles_in_place(values, motion::full_turn(raw.angle_unit()));
    const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
    ranges.emplace_back(*hi - *lo, c);
  }
  std::stable_sort(ranges.begin(), ranges.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < std::min(kDefaultChannelCount, ranges.size()); ++i)
    chosen.push_back(ranges[i].second);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

std::vector<std::size_t> selected_channels(const PlotOptions& options, const motion::Clip& clip,
                                           const std::vector<ChannelName>& names) {
  if (options.channels.empty()) return most_moving_channels(clip);
  std::vector<std::size_t> chosen;
  std::size_t begin = 0;
  while (begin <= options.channels.size()) {
    const std::size_t end = std::min(options.channels.find(',', begin), options.channels.size());
    std::string label = options.channels.substr(begin, end - begin);
    label.erase(0, label.find_first_not_of(' '));
    label.erase(label.find_last_not_of(' ') + 1);
    chosen.push_back(find_channel(names, label, "--channels"));
    begin = end + 1;
  }
  return chosen;
}

void write_fit_report_csv(std::ostream& out, const motion::FitReport& report,
                          const std::vector<ChannelName>& names, const motion::Skeleton& skeleton,
                          motion::AngleUnit unit) {
  out << "channel,label,bone,dof,unit,control_points,max_error,interpolated,frames\n";
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    const motion::ChannelFitReport& channel = report.channels[c];
    out << c << ',' << names[c].label() << ',' << names[c].bone << ',' << names[c].dof << ','
        << channel_unit(skeleton.channel_dofs()[c], unit) << ',' << channel.control_points << ','
        << format_double(channel.max_error) << ',' << (channel.interpolated ? 1 : 0) << ','
        << report.frame_count << '\n';
  }
}

// Bones whose tip heights show the gait: the feet, or else the bone lowest at the cycle start.
std::vector<std::size_t> foot_bones(const motion::Clip& clip, std::size_t start_frame) {
  const motion::Skeleton& skeleton = clip.skeleton;
  std::vector<std::size_t> feet;
  for (std::size_t b = 1; b < skeleton.bone_count(); ++b)
    if (skeleton.bone_name(b).find("foot") != std::string::npos) feet.push_back(b);
  if (!feet.empty() || skeleton.bone_count() < 2) return feet;
  motion::ClipSampler sampler(clip, motion::SampleMode::raw, motion::SampleKind::world_tips, false);
  std::vector<motion::WorldPose> world(skeleton.bone_count());
  sampler.sample(clip.raw.frame_time(start_frame), {.world = world});
  std::size_t lowest = 1;
  for (std::size_t b = 2; b < world.size(); ++b)
    if (world[b].tip.y < world[lowest].tip.y) lowest = b;
  return {lowest};
}

// Heights around the seam at kSeamCycle * T: the loop, and the naive loop that plays frames
// A..B and cuts back to A (the raw clip at A/fps + time within the cycle).
void write_seam_csv(std::ostream& out, const motion::Clip& clip, const motion::LoopClip& loop,
                    const std::vector<std::size_t>& joints) {
  const motion::Skeleton& skeleton = loop.skeleton();
  const motion::RawClip& raw = clip.raw;
  const double period = loop.period();
  const double start = raw.frame_time(loop.report().start_frame);
  const double end = raw.frame_time(loop.report().end_frame);
  const double seam = kSeamCycle * period;
  const auto half_width_frames =
      static_cast<long>(std::floor(std::min(kSeamHalfWidthSeconds, 0.5 * period) * raw.fps()));

  out << "time";
  for (const std::size_t j : joints) {
    const std::string name = j == 0 ? "root" : skeleton.bone_name(j);
    out << ",loop." << name << ".y,naive." << name << ".y";
  }
  out << '\n';
  const auto height = [](std::span<const motion::WorldPose> world, std::size_t j) {
    return j == 0 ? world[0].origin.y : world[j].tip.y;
  };
  std::vector<motion::LocalPose> local(skeleton.bone_count());
  std::vector<motion::WorldPose> world(skeleton.bone_count());
  motion::ClipSampler naive(clip, motion::SampleMode::raw, motion::SampleKind::world_tips, false);
  std::vector<motion::WorldPose> cut(clip.skeleton.bone_count());
  for (long i = -half_width_frames; i <= half_width_frames; ++i) {
    const double time = seam + static_cast<double>(i) / raw.fps();
    if (!motion::LoopSampleJob{&loop, time, local}.Run() ||
        !motion::LocalToWorldJob{&skeleton, local, world}.Run())
      throw std::runtime_error("loop sampling failed at t = " + format_double(time));
    const double in_cycle = time - std::floor(time / period) * period;
    naive.sample(std::clamp(start + in_cycle, start, end), {.world = cut});
    out << format_double(time);
    for (const std::size_t j : joints)
      out << ',' << format_double(height(world, j)) << ',' << format_double(height(cut, j));
    out << '\n';
  }
}

void check_options(const PlotOptions& options) {
  if (options.out_dir.empty()) throw UsageError("--out: give the directory for CSVs and PNGs");
  if (options.cycles < 1 || options.cycles > kMaxCycles)
    throw UsageError("--cycles must be between 1 and " + std::to_string(kMaxCycles) + ", got " +
                     std::to_string(options.cycles));
}

// Bones whose tip heights show the action: toes, hands and head by their CMU names, else
// every bone without children.
std::vector<std::size_t> action_height_bones(const motion::Skeleton& skeleton) {
  std::vector<std::size_t> out;
  for (const char* name : {"ltoes", "rtoes", "lhand", "rhand", "head"})
    if (const int b = skeleton.find_bone(name); b >= 0) out.push_back(static_cast<std::size_t>(b));
  if (!out.empty()) return out;
  std::vector<bool> parent(skeleton.bone_count(), false);
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (skeleton.bone(b).parent >= 0)
      parent[static_cast<std::size_t>(skeleton.bone(b).parent)] = true;
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (!parent[b]) out.push_back(b);
  return out;
}

// kActionCsv and what the script needs to draw it; none when the clip has no detectable action
// (a held pose: nothing to show).
std::optional<ActionPlot> write_action_csv(const fs::path& path, const motion::Clip& clip,
                                           const std::optional<LoopPlot>& loop) {
  const motion::Skeleton& skeleton = clip.skeleton;
  const motion::RawClip& raw = clip.raw;
  motion::LoopAction action;
  try {
    action = motion::detect_loop_action(skeleton, raw);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  const std::vector<std::size_t> bones = action_height_bones(skeleton);
  write_file(path, [&](std::ostream& out) {
    out << "frame,time,speed";
    for (const std::size_t b : bones) out << ',' << skeleton.bone_name(b) << ".y";
    out << '\n';
    std::vector<motion::WorldPose> world(skeleton.bone_count());
    for (std::size_t f = 0; f < raw.frame_count(); ++f) {
      motion::LocalToWorldJob{&skeleton, raw.frame_pose(f), world}.Run();
      out << f << ',' << format_double(raw.frame_time(f)) << ',' << format_double(action.speed[f]);
      for (const std::size_t b : bones) out << ',' << format_double(world[b].tip.y);
      out << '\n';
    }
  });
  ActionPlot plot;
  plot.clip_name = fs::path(clip.origin.motion_file).stem().string();
  plot.first_time = raw.frame_time(action.first_frame);
  plot.last_time = raw.frame_time(action.last_frame);
  plot.threshold = action.threshold;
  for (const std::size_t b : bones) plot.heights.push_back(skeleton.bone_name(b));
  if (loop) {
    plot.has_loop = true;
    plot.loop_start_time = raw.frame_time(loop->start_frame);
    plot.loop_end_time = raw.frame_time(loop->end_frame);
  }
  return plot;
}

fs::path prepare_out_dir(const std::string& out_dir) {
  const fs::path dir(out_dir);
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir))
    throw UsageError("--out: cannot create directory " + out_dir +
                     (error ? ": " + error.message() : std::string(": a file is in the way")));
  return dir;
}

int run_plot(const PlotOptions& options) {
  check_options(options);
  const std::optional<LoopRequest> loop_request =
      options.loop == "none" ? std::nullopt : std::optional(parse_loop_request(options.loop));
  const motion::Clip clip = load_clip(options.asf_path, options.amc_path, options.fps);
  const motion::Skeleton& skeleton = clip.skeleton;
  const std::vector<ChannelName> names = channel_names(skeleton);
  const std::vector<std::size_t> channels = selected_channels(options, clip, names);
  const fs::path dir = prepare_out_dir(options.out_dir);
  const std::string clip_name = fs::path(options.amc_path).stem().string();
  std::vector<fs::path> written;

  const motion::FittedClip fitted = fit_loaded_clip(clip, options.tolerance);
  write_file(dir / kFitCsv,
             [&](std::ostream& out) { motion::write_fit_csv(out, fitted, clip.raw); });
  write_file(dir / kFitReportCsv, [&](std::ostream& out) {
    write_fit_report_csv(out, fitted.report(), names, skeleton, clip.raw.angle_unit());
  });
  written.insert(written.end(), {dir / kFitCsv, dir / kFitReportCsv});
  FitPlot fit_plot{clip_name, options.tolerance, {}, {}, names.size()};
  for (const std::size_t c : channels) {
    fit_plot.channel_labels.push_back(names[c].label());
    fit_plot.channel_units.push_back(
        channel_unit(skeleton.channel_dofs()[c], clip.raw.angle_unit()));
  }

  std::optional<LoopPlot> loop_plot;
  if (loop_request) {
    const motion::LoopClip loop =
        build_loaded_loop(clip, *loop_request, loop_settings(skeleton, std::nullopt));
    const motion::LoopReport& report = loop.report();
    print_loop_warning(clip.origin.motion_file, report);
    write_file(dir / kLoopCsv, [&](std::ostream& out) {
      motion::write_loop_csv(out, loop, options.cycles * loop.period(), clip.raw.fps());
    });
    const std::vector<std::size_t> feet = foot_bones(clip, report.start_frame);
    std::vector<std::size_t> seam_joints{0};
    seam_joints.insert(seam_joints.end(), feet.begin(), feet.end());
    write_file(dir / kLoopSeamCsv,
               [&](std::ostream& out) { write_seam_csv(out, clip, loop, seam_joints); });
    written.insert(written.end(), {dir / kLoopCsv, dir / kLoopSeamCsv});
    loop_plot = LoopPlot{
        clip_name, report.start_frame,         report.end_frame, loop.period(), options.cycles,
        {},        kSeamCycle * loop.period(), {"root"},         0.0,           0.0,
        {}};
    for (const std::size_t b : feet) {
      loop_plot->feet.push_back(skeleton.bone_name(b));
      loop_plot->seam_joints.push_back(skeleton.bone_name(b));
    }
    if (report.transition.synthesized) {
      loop_plot->transition_start = report.transition.start_s;
      loop_plot->transition_seconds = report.transition.seconds;
      for (const char* hand : {"lhand", "rhand"})
        if (skeleton.find_bone(hand) >= 0) loop_plot->hands.emplace_back(hand);
    }
  }

  const std::optional<ActionPlot> action_plot = write_action_csv(dir / kActionCsv, clip, loop_plot);
  if (action_plot) written.push_back(dir / kActionCsv);

  const std::optional<FitPlot> fit_plot_opt(fit_plot);
  write_file(dir / kPlotScript, [&](std::ostream& out) {
    out << make_plot_script(fit_plot_opt, loop_plot, action_plot);
  });
  written.push_back(dir / kPlotScript);
  for (const fs::path& path : written) std::cout << "wrote " << path.string() << '\n';
  if (options.multilevel)
    write_multilevel_plots(clip, names,
                           {dir, clip_name, options.tolerance, channels, loop_request});

  const std::optional<fs::path> gnuplot = find_on_path("gnuplot");
  if (!gnuplot) {
    std::cout << "gnuplot not found on PATH: no PNGs rendered. Install gnuplot (Debian: "
                 "gnuplot-nox) and run: cd "
              << dir.string() << " && gnuplot " << kPlotScript << '\n';
    return kExitOk;
  }
  const ToolResult result = run_tool(*gnuplot, {kPlotScript}, dir);
  if (!result.ok)
    throw std::runtime_error(gnuplot->string() + " " + kPlotScript + " in " + dir.string() + ": " +
                             result.failure);
  for (const std::string& image : plot_images(fit_plot_opt, loop_plot, action_plot)) {
    if (!fs::is_regular_file(dir / image) || fs::file_size(dir / image) == 0)
      throw std::runtime_error("gnuplot did not render " + (dir / image).string());
    std::cout << "rendered " << (dir / image).string() << '\n';
  }
  return kExitOk;
}

}  // namespace

Command add_plot_command(CLI::App& parent) {
  auto options = std::make_shared<PlotOptions>();
  CLI::App* app = parent.add_subcommand(
      "plot", "Write CSVs of the fitted and looped clip and render them with gnuplot");
  add_clip_files(*app, options->asf_path, options->amc_path);
  app->add_option("--out", options->out_dir, "Directory for the CSVs, plots.gnuplot and PNGs")
      ->required();
  app->add_option("--tolerance", options->tolerance, "Fit tolerance (world distance, units)")
      ->capture_default_str();
  app->add_option(
         "--loop", options->loop,
         "Cycle window A:B, 'auto' (holding the action), 'auto-any', or 'none' for no loop")
      ->capture_default_str();
  app->add_option("--channels", options->channels,
                  "Channels to plot raw vs fitted, e.g. lfemur.rx,ltibia.rx (default: the four "
                  "non-root channels that move most)");
  app->add_option("--cycles", options->cycles, "Loop cycles to plot")->capture_default_str();
  app->add_flag("--multilevel", options->multilevel,
                "Also plot the multilevel fit: per-level decomposition of the channels, levels "
                "per joint, a low-band edit, and the multilevel loop's seam next to the "
                "single-level loop's");
  add_fps_option(*app, options->fps);
  return {app, [options] { return run_plot(*options); }};
}

}  // namespace mocap::cli
