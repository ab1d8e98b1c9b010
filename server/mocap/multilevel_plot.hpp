#pragma once
// `mocap plot --multilevel`: CSVs and a gnuplot script of the multilevel fit (per-level
// decomposition of chosen channels, levels per joint, a band edit), and, with a loop window,
// the seam of the multilevel loop next to the single-level loop. Rendered when gnuplot is on
// PATH.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "channel_names.hpp"
#include "clip_building.hpp"
#include "clip_loading.hpp"

namespace mocap::cli {

inline constexpr const char* kMultilevelLevelsCsv = "multilevel_levels.csv";
inline constexpr const char* kMultilevelJointsCsv = "multilevel_joints.csv";
inline constexpr const char* kMultilevelEditCsv = "multilevel_edit.csv";
inline constexpr const char* kMultilevelSeamCsv = "multilevel_loop_seam.csv";
inline constexpr const char* kMultilevelScript = "multilevel.gnuplot";

struct MultilevelPlotRequest {
  std::filesystem::path dir;
  std::string clip_name;
  double tolerance = 0.01;
  std::vector<std::size_t> channels;  // decomposed channels (at least one)
  std::optional<LoopRequest> loop;    // seam comparison when set
};

// Writes the CSVs and the script, runs gnuplot when available and prints what it wrote or
// rendered. UsageError for files that cannot be written; std::runtime_error when gnuplot fails.
void write_multilevel_plots(const motion::Clip& clip, const std::vector<ChannelName>& names,
                            const MultilevelPlotRequest& request);

}  // namespace mocap::cli
