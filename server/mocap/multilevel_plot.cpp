#include "multilevel_plot.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "command.hpp"
#include "external_tool.hpp"
#include "json_writer.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/loop_action.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/multilevel_clip.hpp"
#include "mocap/motion/multilevel_loop.hpp"
#include "multilevel_cli.hpp"
#include "output_file.hpp"

namespace mocap::cli {

namespace {

namespace fs = std::filesystem;

constexpr const char* kJointsPng = "multilevel_joints.png";
constexpr const char* kEditPng = "multilevel_edit.png";
constexpr const char* kSeamPng = "multilevel_loop_seam.png";
constexpr double kSeamHalfWidthSeconds = 0.25;
constexpr std::size_t kLowBand = 2;  // levels 0-1: the gesture, for the edit example

std::string levels_png(const std::string& label) { return "multilevel_" + label + ".png"; }

std::string quote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::vector<double> unwrapped_channel(const motion::RawClip& raw, std::size_t c, motion::Dof dof) {
  std::vector<double> values(raw.frame_count());
  for (std::size_t f = 0; f < values.size(); ++f) values[f] = raw.frame_channels(f)[c];
  if (motion::is_angle(dof))
    motion::unwrap_angles_in_place(values, motion::full_turn(raw.angle_unit()));
  return values;
}

// Per frame: raw, each level's own curve, and the running sums over levels 0..k.
void write_levels_csv(std::ostream& out, const motion::MultilevelClip& clip,
                      const motion::RawClip& raw, const std::vector<ChannelName>& names,
                      const std::vector<std::size_t>& channels) {
  out << "time";
  for (const std::size_t c : channels) {
    const std::string label = names[c].label();
    out << ',' << label << ".raw";
    for (std::size_t k = 0; k < clip.channels()[c].level_count(); ++k)
      out << ',' << label << ".L" << k << ',' << label << ".sum" << k;
  }
  out << '\n';
  std::vector<std::vector<double>> samples;
  for (const std::size_t c : channels)
    samples.push_back(unwrapped_channel(raw, c, clip.skeleton().channel_dofs()[c]));
  for (std::size_t f = 0; f < raw.frame_count(); ++f) {
    const double t = raw.frame_time(f);
    out << format_double(t);
    for (std::size_t i = 0; i < channels.size(); ++i) {
      const motion::MultilevelBSpline& s = clip.channels()[channels[i]];
      out << ',' << format_double(samples[i][f]);
      double sum = 0.0;
      for (const motion::CubicBSpline& level : s.levels()) {
        const double v = level.value(t);
        sum += v;
        out << ',' << format_double(v) << ',' << format_double(sum);
      }
    }
    out << '\n';
  }
}

// The first chosen channel: original, its low band, low band + offset, low band halved about
// its mean; the high bands are kept in the edited curves.
struct EditExample {
  std::string label;
  double offset = 0.0;
  double mean = 0.0;
};

EditExample write_edit_csv(std::ostream& out, const motion::MultilevelClip& clip,
                           const std::vector<ChannelName>& names, std::size_t c) {
  const motion::MultilevelBSpline& s = clip.channels()[c];
  const std::vector<double> low(kLowBand, 1.0);
  double lo = 1e300, hi = -1e300, mean = 0.0;
  for (std::size_t f = 0; f < clip.frame_count(); ++f) {
    const double v = s.value(clip.frame_time(f));
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    mean += s.value(clip.frame_time(f), low);
  }
  mean /= static_cast<double>(clip.frame_count());
  // A round offset of about a quarter of the channel's range.
  const double offset = std::max(1.0, 5.0 * std::round(0.05 * (hi - lo)));
  EditExample example{names[c].label(), offset, mean};
  const motion::MultilevelBSpline shifted = motion::offset_low_band(s, example.offset);
  const motion::MultilevelBSpline scaled =
      motion::scale_low_band(s, std::min(kLowBand, s.level_count()), 0.5, mean);
  out << "time,original,low,offset,scaled\n";
  for (std::size_t f = 0; f < clip.frame_count(); ++f) {
    const double t = clip.frame_time(f);
    out << format_double(t) << ',' << format_double(s.value(t)) << ','
        << format_double(s.value(t, low)) << ',' << format_double(shifted.value(t)) << ','
        << format_double(scaled.value(t)) << '\n';
  }
  return example;
}

struct SeamComparison {
  motion::LoopWindow window;
  double period = 0.0;
  motion::LoopQuality single, multi;
  std::vector<std::string> joints;
};

std::vector<std::size_t> feet(const motion::Skeleton& skeleton) {
  std::vector<std::size_t> out;
  for (std::size_t b = 1; b < skeleton.bone_count(); ++b)
    if (skeleton.bone_name(b).find("foot") != std::string::npos) out.push_back(b);
  return out;
}

SeamComparison write_seam_csv(std::ostream& out, const motion::Clip& clip,
                              const LoopRequest& request) {
  const motion::Skeleton& skeleton = clip.skeleton;
  const motion::RawClip& raw = clip.raw;
  const motion::LoopSettings settings = loop_settings(skeleton, std::nullopt);
  SeamComparison result;
  try {
    result.window = motion::choose_loop_window(skeleton, raw, request.choice(), settings.search);
  } catch (const std::exception& e) {
    throw UsageError(clip.origin.motion_file + ": --loop: " + e.what());
  }
  const motion::LoopClip single = motion::build_loop_clip(skeleton, raw, result.window, settings);
  const motion::MultilevelLoop multi = motion::build_multilevel_loop(skeleton, raw, result.window);
  result.period = multi.period();
  const motion::LoopPoseFn single_pose = [&](double t, std::span<motion::LocalPose> o) {
    motion::LoopSampleJob{&single, t, o}.Run();
  };
  const motion::LoopPoseFn multi_pose = [&](double t, std::span<motion::LocalPose> o) {
    motion::MultilevelLoopSampleJob{&multi, t, {}, o}.Run();
  };
  const std::size_t a = result.window.start_frame, b = result.window.end_frame;
  result.single = motion::measure_loop_quality(skeleton, raw, a, b, single.period(), single_pose);
  result.multi = motion::measure_loop_quality(skeleton, raw, a, b, multi.period(), multi_pose);

  std::vector<std::size_t> joints{0};
  for (const std::size_t f : feet(skeleton)) joints.push_back(f);
  out << "time";
  for (const std::size_t j : joints) {
    const std::string name = j == 0 ? "root" : skeleton.bone_name(j);
    result.joints.push_back(name);
    out << ",single." << name << ".y,multi." << name << ".y,naive." << name << ".y";
  }
  out << '\n';
  std::vector<motion::LocalPose> local(skeleton.bone_count());
  std::vector<motion::WorldPose> ws(skeleton.bone_count()), wm(skeleton.bone_count()),
      wn(skeleton.bone_count());
  const auto height = [](const std::vector<motion::WorldPose>& w, std::size_t j) {
    return j == 0 ? w[0].origin.y : w[j].tip.y;
  };
  const double seam = 3.0 * result.period;
  const auto half = static_cast<long>(
      std::floor(std::min(kSeamHalfWidthSeconds, 0.5 * result.period) * raw.fps()));
  for (long i = -half; i <= half; ++i) {
    const double t = seam + static_cast<double>(i) / raw.fps();
    single_pose(t, local);
    motion::LocalToWorldJob{&skeleton, local, ws}.Run();
    multi_pose(t, local);
    motion::LocalToWorldJob{&skeleton, local, wm}.Run();
    const double in_cycle = t - std::floor(t / result.period) * result.period;
    motion::RawSampleJob{&raw, raw.frame_time(a) + in_cycle, local}.Run();
    motion::LocalToWorldJob{&skeleton, local, wn}.Run();
    out << format_double(t);
    for (const std::size_t j : joints)
      out << ',' << format_double(height(ws, j)) << ',' << format_double(height(wm, j)) << ','
          << format_double(height(wn, j));
    out << '\n';
  }
  return result;
}

std::string make_script(const MultilevelPlotRequest& request, const motion::MultilevelClip& clip,
                        const std::vector<ChannelName>& names, const EditExample& edit,
                        const std::optional<SeamComparison>& seam, double max_levels) {
  std::ostringstream out;
  out << "# Written by `mocap plot --multilevel`; run `gnuplot " << kMultilevelScript
      << "` here to render the PNGs.\n"
      << "set datafile separator comma\n"
      << "png_term = (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) ? 'pngcairo' : 'png'\n"
      << "set grid lc rgb '#dddddd'\n"
      << "# Coarse levels dark blue, fine levels orange.\n"
      << "set palette defined (0 '#08306b', 0.5 '#6a51a3', 1 '#fd8d3c')\nunset colorbox\n\n";
  for (const std::size_t c : request.channels) {
    const std::string label = names[c].label();
    const std::size_t levels = clip.channels()[c].level_count();
    out << "set terminal @png_term size 900,640 noenhanced\n"
        << "set output " << quote(levels_png(label)) << "\n"
        << "set multiplot layout 2,1 title "
        << quote(request.clip_name + ": " + label + ", " + std::to_string(levels) + " levels")
        << "\nset key outside right top\nset lmargin at screen 0.1\nset rmargin at screen 0.8\n"
        << "set ylabel 'value'\nunset xlabel\n"
        << "plot " << quote(kMultilevelLevelsCsv) << " using 'time':" << quote(label + ".raw")
        << " with points pt 7 ps 0.3 lc rgb '#999999' title 'raw'";
    for (std::size_t k = 0; k < levels; ++k)
      out << ", \\\n     '' using 'time':" << quote(label + ".sum" + std::to_string(k))
          << " with lines lw 1.2 lc palette frac "
          << format_double(levels > 1 ? double(k) / double(levels - 1) : 0.0) << " title "
          << quote("levels 0-" + std::to_string(k));
    out << "\nset ylabel 'level alone'\nset xlabel 'time (s)'\nplot ";
    for (std::size_t k = 1; k < levels; ++k)
      out << (k > 1 ? ", \\\n     " : "") << quote(kMultilevelLevelsCsv)
          << " using 'time':" << quote(label + ".L" + std::to_string(k))
          << " with lines lc palette frac "
          << format_double(levels > 1 ? double(k) / double(levels - 1) : 0.0) << " title "
          << quote("level " + std::to_string(k));
    if (levels < 2) out << "0 with lines title 'no detail levels'";
    out << "\nunset multiplot\nset lmargin\nset rmargin\nunset xlabel\n\n";
  }
  out << "set terminal @png_term size 1000,420 noenhanced\nset output " << quote(kJointsPng)
      << "\nset title "
      << quote(request.clip_name + ": levels per joint, tolerance " +
               format_double(request.tolerance) + " units")
      << "\nset style fill solid 0.7\nset boxwidth 0.7\nset yrange [0:"
      << format_double(max_levels + 1) << "]\nset xtics rotate by -60 font ',8'\nunset key\n"
      << "set ylabel 'levels'\nplot " << quote(kMultilevelJointsCsv)
      << " using 0:'levels':xtic(stringcolumn('bone')) with boxes lc rgb '#1f77b4'\n"
      << "set yrange [*:*]\nset xtics norotate font ''\nunset title\nset key\n\n";
  out << "set terminal @png_term size 900,420 noenhanced\nset output " << quote(kEditPng)
      << "\nset title "
      << quote(request.clip_name + ": " + edit.label + ", low band (levels 0-" +
               std::to_string(kLowBand - 1) + ") edited, detail kept")
      << "\nset key outside right top\nset xlabel 'time (s)'\nset ylabel 'value'\nplot "
      << quote(kMultilevelEditCsv)
      << " using 'time':'original' with lines lw 1.5 lc rgb 'black' title 'original', \\\n"
      << "     '' using 'time':'low' with lines dt 2 lc rgb '#888888' title 'low band', \\\n"
      << "     '' using 'time':'offset' with lines lc rgb '#d62728' title "
      << quote("low + " + format_double(edit.offset)) << ", \\\n"
      << "     '' using 'time':'scaled' with lines lc rgb '#2ca02c' title 'low x 0.5'\n"
      << "unset title\n\n";
  if (seam) {
    out << "set terminal @png_term size 900," << 200 * seam->joints.size() + 60
        << " noenhanced\nset output " << quote(kSeamPng) << "\nset multiplot layout "
        << seam->joints.size() << ",1 title "
        << quote(request.clip_name + ": heights across the seam of cycles 3|4, window " +
                 std::to_string(seam->window.start_frame) + ".." +
                 std::to_string(seam->window.end_frame))
        << "\nset key outside right top\nset lmargin at screen 0.1\nset rmargin at screen 0.78\n"
        << "set arrow 1 from " << format_double(3 * seam->period) << ", graph 0 to "
        << format_double(3 * seam->period) << ", graph 1 nohead dt 3 lc rgb '#888888'\n";
    for (const std::string& j : seam->joints)
      out << "set ylabel " << quote(j + " height") << "\nplot " << quote(kMultilevelSeamCsv)
          << " using 'time':" << quote("naive." + j + ".y")
          << " with lines dt 2 lc rgb '#aaaaaa' title 'naive cut', \\\n     '' using 'time':"
          << quote("single." + j + ".y")
          << " with lines lw 1.5 lc rgb '#1f77b4' title 'single-level', \\\n"
          << "     '' using 'time':" << quote("multi." + j + ".y")
          << " with lines lw 1.5 lc rgb '#d62728' title 'multilevel'\n";
    out << "unset multiplot\nunset arrow 1\n";
  }
  return out.str();
}

}  // namespace

void write_multilevel_plots(const motion::Clip& clip, const std::vector<ChannelName>& names,
                            const MultilevelPlotRequest& request) {
  if (request.channels.empty()) throw UsageError("--multilevel: no channels to plot");
  const motion::MultilevelClip multilevel = fit_loaded_multilevel(clip, request.tolerance);
  std::vector<fs::path> written;
  const auto write = [&](const char* name, const std::function<void(std::ostream&)>& body) {
    write_file(request.dir / name, body);
    written.push_back(request.dir / name);
  };
  write(kMultilevelLevelsCsv, [&](std::ostream& out) {
    write_levels_csv(out, multilevel, clip.raw, names, request.channels);
  });
  double max_levels = 0;
  write(kMultilevelJointsCsv, [&](std::ostream& out) {
    out << "bone,levels\n";
    const motion::Skeleton& skeleton = multilevel.skeleton();
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
      if (skeleton.bone(b).channel_count == 0) continue;
      out << skeleton.bone_name(b) << ',' << multilevel.report().bone_levels[b] << '\n';
      max_levels = std::max(max_levels, double(multilevel.report().bone_levels[b]));
    }
  });
  EditExample edit;
  write(kMultilevelEditCsv, [&](std::ostream& out) {
    edit = write_edit_csv(out, multilevel, names, request.channels.front());
  });
  std::optional<SeamComparison> seam;
  if (request.loop)
    write(kMultilevelSeamCsv,
          [&](std::ostream& out) { seam = write_seam_csv(out, clip, *request.loop); });
  write(kMultilevelScript, [&](std::ostream& out) {
    out << make_script(request, multilevel, names, edit, seam, max_levels);
  });
  for (const fs::path& path : written) std::cout << "wrote " << path.string() << '\n';
  std::cout << "multilevel: world error max " << format_double(multilevel.report().max_tip_error)
            << ", " << multilevel.report().control_points << " control points\n";
  if (seam) {
    const auto line = [](const char* name, const motion::LoopQuality& q) {
      std::cout << "  " << name << ": seam position " << format_double(q.seam_position)
                << ", velocity " << format_double(q.seam_velocity) << ", acceleration "
                << format_double(q.seam_acceleration) << "; fidelity max "
                << format_double(q.max_error) << ", rms " << format_double(q.rms_error) << '\n';
    };
    std::cout << "loop " << seam->window.start_frame << ".." << seam->window.end_frame
              << " (raw frame steps, median: position " << format_double(seam->single.raw_position)
              << ", velocity " << format_double(seam->single.raw_velocity) << ", acceleration "
              << format_double(seam->single.raw_acceleration) << ")\n";
    line("single-level", seam->single);
    line("multilevel  ", seam->multi);
  }

  const std::optional<fs::path> gnuplot = find_on_path("gnuplot");
  if (!gnuplot) {
    std::cout << "gnuplot not found on PATH: no multilevel PNGs rendered (cd "
              << request.dir.string() << " && gnuplot " << kMultilevelScript << ")\n";
    return;
  }
  const ToolResult result = run_tool(*gnuplot, {kMultilevelScript}, request.dir);
  if (!result.ok)
    throw std::runtime_error(gnuplot->string() + " " + kMultilevelScript + " in " +
                             request.dir.string() + ": " + result.failure);
  std::vector<std::string> images{kJointsPng, kEditPng};
  for (const std::size_t c : request.channels) images.push_back(levels_png(names[c].label()));
  if (seam) images.push_back(kSeamPng);
  for (const std::string& image : images) {
    if (!fs::is_regular_file(request.dir / image) || fs::file_size(request.dir / image) == 0)
      throw std::runtime_error("gnuplot did not render " + (request.dir / image).string());
    std::cout << "rendered " << (request.dir / image).string() << '\n';
  }
}

}  // namespace mocap::cli
