#include "plot_script.hpp"

#include <cstdio>
#include <sstream>

#include "json_writer.hpp"

namespace mocap::cli {

namespace {

constexpr const char* kFitChannelsPng = "fit_channels.png";
constexpr const char* kFitErrorPng = "fit_error.png";
constexpr const char* kLoopPathPng = "loop_path.png";
constexpr const char* kLoopFeetPng = "loop_feet.png";
constexpr const char* kLoopSeamPng = "loop_seam.png";
constexpr const char* kActionPng = "action.png";

// Stacked panels share their x extent only with fixed margins (keys differ in width).
constexpr const char* kFixedMargins = "set lmargin at screen 0.12\nset rmargin at screen 0.79\n";
constexpr const char* kAutoMargins = "set lmargin\nset rmargin\n";

// A gnuplot single-quoted string: no escapes are interpreted, '' stands for one quote.
std::string quote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string number(double value) { return format_double(value); }

// For titles: seconds to the millisecond.
std::string seconds(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", value);
  return text;
}

void write_preamble(std::ostringstream& out) {
  out << "# Written by `mocap plot`; run `gnuplot " << kPlotScript
      << "` in this directory to render the PNGs.\n"
      << "set datafile separator comma\n"
      << "# pngcairo when this gnuplot has it (nicer lines), the libgd png terminal otherwise.\n"
      << "png_term = (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) ? 'pngcairo' : 'png'\n"
      << "set grid lc rgb '#dddddd'\n"
      << "set key top right\n\n";
}

void set_terminal(std::ostringstream& out, int width, int height, const char* image) {
  // noenhanced: clip names like 09_06 must not turn into subscripts.
  out << "set terminal @png_term size " << width << "," << height << " noenhanced\n"
      << "set output " << quote(image) << "\n";
}

void write_fit_plots(std::ostringstream& out, const FitPlot& fit) {
  const auto panels = static_cast<int>(fit.channel_labels.size()) + 1;
  out << "# Raw samples vs the fitted splines, then the world error of the fitted pose.\n";
  set_terminal(out, 900, 170 * panels + 40, kFitChannelsPng);
  out << "set key outside right top\n"
      << kFixedMargins << "set multiplot layout " << panels << ",1 title "
      << quote(fit.clip_name + ": raw vs fitted channels, tolerance " + number(fit.tolerance) +
               " units")
      << "\n";
  for (std::size_t c = 0; c < fit.channel_labels.size(); ++c) {
    const std::string& label = fit.channel_labels[c];
    out << "set ylabel " << quote(label + " (" + fit.channel_units[c] + ")") << "\n"
        << "unset xlabel\n"
        << "plot " << quote(kFitCsv) << " using 'time':" << quote(label + ".raw")
        << " with points pt 7 ps 0.4 lc rgb '#888888' title 'raw', \\\n"
        << "     '' using 'time':" << quote(label + ".fit")
        << " with lines lw 1.5 lc rgb '#1f77b4' title 'fit'\n";
  }
  out << "set ylabel 'world error (units)'\nset xlabel 'time (s)'\n"
      << "set yrange [0:" << number(1.1 * fit.tolerance) << "]\nset ytics "
      << number(fit.tolerance / 2) << "\n"
      << "plot " << quote(kFitCsv)
      << " using 'time':'world_error' with lines lc rgb '#d62728' title 'max error', \\\n"
      << "     " << number(fit.tolerance) << " with lines dt 2 lc rgb 'black' title 'tolerance'\n"
      << "unset multiplot\nunset xlabel\nunset ylabel\nset yrange [*:*]\nset ytics auto\n"
      << "set key inside top right\n"
      << kAutoMargins << "\n";

  out << "# Per-channel max error (channel units) and control points, from the fit report.\n";
  set_terminal(out, 1100, 700, kFitErrorPng);
  out << "set multiplot layout 2,1 title "
      << quote(fit.clip_name + ": fit report per channel, tolerance " + number(fit.tolerance) +
               " units")
      << "\n"
      << "set style fill solid 0.8 noborder\nset boxwidth 0.8\n"
      << "set xrange [-1:" << fit.channel_count << "]\n"
      << "set xtics rotate by 90 right font ',7'\nset ylabel 'max channel error'\n"
      << "set format x ''\n"
      << "plot " << quote(kFitReportCsv)
      << " using 0:(strcol('unit') eq 'units' ? NaN : column('max_error')) with boxes lc rgb "
         "'#1f77b4' title 'angles (deg or rad)', \\\n"
      << "     '' using 0:(strcol('unit') eq 'units' ? column('max_error') : NaN) with boxes lc "
         "rgb '#ff7f0e' title 'translations (units)'\n"
      << "set format x '% h'\nset ylabel 'control points'\n"
      << "plot " << quote(kFitReportCsv)
      << " using 0:'control_points':xtic(strcol('label')) with boxes lc rgb '#2ca02c' title "
         "'control points', \\\n"
      << "     '' using 0:'frames' with lines dt 2 lc rgb 'black' title 'raw frames'\n"
      << "unset multiplot\nset xtics norotate font ''\nset xrange [*:*]\nunset ylabel\n"
      << "unset boxwidth\nset style fill empty\n\n";
}

void cycle_lines(std::ostringstream& out, const LoopPlot& loop) {
  out << "unset arrow\n";
  for (int k = 1; k < loop.cycles; ++k)
    out << "set arrow from " << number(k * loop.period) << ", graph 0 to "
        << number(k * loop.period) << ", graph 1 nohead dt 3 lc rgb '#999999'\n";
}

void write_loop_plots(std::ostringstream& out, const LoopPlot& loop) {
  const std::string window = "frames " + std::to_string(loop.start_frame) + ":" +
                             std::to_string(loop.end_frame) + ", period " + seconds(loop.period) +
                             " s";
  out << "# Root path seen from above over every cycle; a dot where each cycle starts.\n"
      << "cycle_start(p) = (p < 1e-6 || p > 1 - 1e-6)\n";
  set_terminal(out, 900, 600, kLoopPathPng);
  out << "set title "
      << quote(loop.clip_name + ": loop root path from above, " + std::to_string(loop.cycles) +
               " cycles (" + window + "), axes not to scale")
      << "\n"
      << "set xlabel 'root z (units)'\nset ylabel 'root x (units)'\n"
      << "plot " << quote(kLoopCsv)
      << " using 'root.z':'root.x':(column('cycle')) with lines lw 1.5 lc variable notitle, "
         "\\\n"
      << "     '' using (cycle_start(column('phase')) ? column('root.z') : NaN):'root.x' with "
         "points pt 7 ps 1.2 lc rgb 'black' title 'cycle start'\n\n";

  out << "# Foot heights over the cycles; dotted lines are the seams.\n";
  set_terminal(out, 900, 450, kLoopFeetPng);
  cycle_lines(out, loop);
  const bool transition = loop.transition_seconds > 0.0;
  if (transition)
    for (int c = 0; c < loop.cycles; ++c) {
      const double from = c * loop.period + loop.transition_start;
      out << "set object " << 10 + c << " rect from " << number(from) << ", graph 0 to "
          << number(from + loop.transition_seconds)
          << ", graph 1 behind fillcolor rgb '#ffbb78' fillstyle solid 0.35 noborder\n";
    }
  out << "set title "
      << quote(loop.clip_name + (transition ? ": foot and hand heights" : ": foot heights") +
               " over the loop (" + window + ")" +
               (transition ? ", synthesised transition shaded" : ""))
      << "\n"
      << "set xlabel 'time (s)'\nset ylabel 'tip height y (units)'\n"
      << "plot ";
  std::vector<std::string> tips = loop.feet;
  if (transition) tips.insert(tips.end(), loop.hands.begin(), loop.hands.end());
  for (std::size_t f = 0; f < tips.size(); ++f)
    out << (f == 0 ? "" : ", \\\n     ") << quote(kLoopCsv)
        << " using 'time':" << quote(tips[f] + ".tip.y") << " with lines lw 1.5 title "
        << quote(tips[f]);
  out << "\nunset arrow\n";
  if (transition)
    for (int c = 0; c < loop.cycles; ++c) out << "unset object " << 10 + c << "\n";
  out << "\n";

  out << "# Close-up of the seam between cycles 3 and 4: the loop vs cutting frame B back to A.\n";
  const auto panels = static_cast<int>(loop.seam_joints.size());
  set_terminal(out, 900, 220 * panels + 40, kLoopSeamPng);
  out << "unset title\nset key outside right top\nset autoscale xfix\n"
      << kFixedMargins << "set arrow from " << number(loop.seam_time) << ", graph 0 to "
      << number(loop.seam_time) << ", graph 1 nohead dt 2 lw 1.5 lc rgb '#444444'\n"
      << "set multiplot layout " << panels << ",1 title "
      << quote(loop.clip_name + ": seam close-up (dashed: the seam at t = 3T), loop vs naive cut")
      << "\n";
  for (int j = 0; j < panels; ++j) {
    const std::string& joint = loop.seam_joints[static_cast<std::size_t>(j)];
    out << "set ylabel " << quote(joint + " height (units)") << "\n"
        << (j + 1 == panels ? "set xlabel 'time (s)'\n" : "unset xlabel\n") << "plot "
        << quote(kLoopSeamCsv) << " using 'time':" << quote("naive." + joint + ".y")
        << " with linespoints pt 7 ps 0.4 lc rgb '#d62728' title 'cut B to A', \\\n"
        << "     '' using 'time':" << quote("loop." + joint + ".y")
        << " with linespoints pt 7 ps 0.4 lc rgb '#1f77b4' title 'loop'\n";
  }
  out << "unset multiplot\nunset arrow\nset key inside top right\nset autoscale x\n"
      << kAutoMargins << "\n";
}

// Speed and heights over the clip, the action span shaded orange, the loop window blue.
void write_action_plot(std::ostringstream& out, const ActionPlot& action) {
  out << "# The action: end-effector speed and heights over the clip.\n";
  set_terminal(out, 900, 560, kActionPng);
  const auto shade = [&](int id, double from, double to, const char* colour) {
    out << "set object " << id << " rect from " << number(from) << ", graph 0 to " << number(to)
        << ", graph 1 behind fillcolor rgb '" << colour << "' fillstyle solid 0.35 noborder\n";
  };
  shade(1, action.first_time, action.last_time, "#ffbb78");
  if (action.has_loop) shade(2, action.loop_start_time, action.loop_end_time, "#aec7e8");
  out << "set key outside right top\nset autoscale xfix\n"
      << kFixedMargins << "set multiplot layout 2,1 title "
      << quote(action.clip_name + ": the action (orange)" +
               (action.has_loop ? std::string(", the loop window (blue)") : std::string()))
      << "\n"
      << "set ylabel 'end-effector speed (units/s)'\nunset xlabel\n"
      << "plot " << quote(kActionCsv)
      << " using 'time':'speed' with lines lw 1.5 lc rgb '#1f77b4' title 'speed', \\\n"
      << "     " << number(action.threshold)
      << " with lines dt 2 lc rgb 'black' title 'threshold'\n"
      << "set ylabel 'height (units)'\nset xlabel 'time (s)'\nplot";
  for (std::size_t h = 0; h < action.heights.size(); ++h)
    out << (h == 0 ? " " : ", \\\n     ") << quote(kActionCsv)
        << " using 'time':" << quote(action.heights[h] + ".y") << " with lines lw 1.5 title "
        << quote(action.heights[h]);
  out << "\nunset multiplot\nunset object 1\nunset object 2\nset key inside top right\n"
      << "set autoscale x\n"
      << kAutoMargins << "\n";
}

}  // namespace

std::vector<std::string> plot_images(const std::optional<FitPlot>& fit,
                                     const std::optional<LoopPlot>& loop,
                                     const std::optional<ActionPlot>& action) {
  std::vector<std::string> images;
  if (fit) images.insert(images.end(), {kFitChannelsPng, kFitErrorPng});
  if (loop) images.insert(images.end(), {kLoopPathPng, kLoopFeetPng, kLoopSeamPng});
  if (action) images.emplace_back(kActionPng);
  return images;
}

std::string make_plot_script(const std::optional<FitPlot>& fit, const std::optional<LoopPlot>& loop,
                             const std::optional<ActionPlot>& action) {
  std::ostringstream out;
  write_preamble(out);
  if (fit) write_fit_plots(out, *fit);
  if (loop) write_loop_plots(out, *loop);
  if (action) write_action_plot(out, *action);
  return out.str();
}

}  // namespace mocap::cli
