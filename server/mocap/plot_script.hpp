#pragma once
// The gnuplot script `mocap plot` writes beside its CSV files. It reads them by name from the
// current directory and renders PNGs with pngcairo when gnuplot has it, else with png.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace mocap::cli {

// File names inside the --out directory.
inline constexpr const char* kFitCsv = "fit.csv";                 // write_fit_csv
inline constexpr const char* kFitReportCsv = "fit_channels.csv";  // per-channel FitReport
inline constexpr const char* kLoopCsv = "loop.csv";               // write_loop_csv
inline constexpr const char* kLoopSeamCsv = "loop_seam.csv";      // loop vs naive cut heights
inline constexpr const char* kActionCsv = "action.csv";           // end-effector speed, heights
inline constexpr const char* kPlotScript = "plots.gnuplot";

struct FitPlot {
  std::string clip_name;
  double tolerance = 0.0;
  // Chosen channels: CSV label ("lfemur.rx") and the axis unit ("deg", "units").
  std::vector<std::string> channel_labels;
  std::vector<std::string> channel_units;
  std::size_t channel_count = 0;  // rows of kFitReportCsv
};

struct LoopPlot {
  std::string clip_name;
  std::size_t start_frame = 0;
  std::size_t end_frame = 0;
  double period = 0.0;
  int cycles = 0;
  std::vector<std::string> feet;         // bones whose tip heights are plotted
  double seam_time = 0.0;                // centre of the close-up in kLoopSeamCsv
  std::vector<std::string> seam_joints;  // "root" or bone names; columns loop.J.y, naive.J.y
  // A cycle closed through a synthesised transition: where it starts in the cycle and how
  // long it is (seconds; 0: none), shaded in every cycle of the heights plot, and the hands
  // drawn with the feet.
  double transition_start = 0.0;
  double transition_seconds = 0.0;
  std::vector<std::string> hands;
};

// The clip's action (loop_action.hpp) over the whole recording: kActionCsv has columns
// frame, time, speed and `<bone>.y` for every bone in `heights`.
struct ActionPlot {
  std::string clip_name;
  double first_time = 0.0;  // the action span, seconds
  double last_time = 0.0;
  double threshold = 0.0;  // units/s
  std::vector<std::string> heights;
  bool has_loop = false;  // the loop's window, seconds, shaded too
  double loop_start_time = 0.0;
  double loop_end_time = 0.0;
};

// Names of the PNGs the script renders for these inputs.
std::vector<std::string> plot_images(const std::optional<FitPlot>& fit,
                                     const std::optional<LoopPlot>& loop,
                                     const std::optional<ActionPlot>& action = std::nullopt);

std::string make_plot_script(const std::optional<FitPlot>& fit, const std::optional<LoopPlot>& loop,
                             const std::optional<ActionPlot>& action = std::nullopt);

}  // namespace mocap::cli
