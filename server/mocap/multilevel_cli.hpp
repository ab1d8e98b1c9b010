#pragma once
// Multilevel B-spline support shared by `mocap fit --multilevel`, `mocap sample --levels` and
// `mocap plot --multilevel`: building the clip, level selections, the JSON fields and a pose
// sampler for band-limited motion.

#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "channel_names.hpp"
#include "clip_loading.hpp"
#include "json_writer.hpp"
#include "mocap/motion/multilevel_clip.hpp"
#include "pose_sampler.hpp"

namespace mocap::cli {

// fit_multilevel_clip on clip.raw; the library's rejections as UsageError naming the motion.
motion::MultilevelClip fit_loaded_multilevel(const motion::Clip& clip, double tolerance);

// Level weights from `--levels` ("0-2", "1", "0,2,4-5": listed levels weight 1, others 0) or
// `--level-weights` ("1,1,0.5": weight of level k at position k). At most one may be given;
// nullopt when neither is. UsageError naming the option for anything malformed.
std::optional<std::vector<double>> parse_level_selection(const std::string& levels,
                                                         const std::string& weights);

// "multilevel": {coarse_control_points, max_error, rms_error, control_points, rounds,
// joints: [{bone, levels}], most_levels: [...], fewest_levels: [...]} for `mocap fit --json`.
void write_multilevel_summary(JsonWriter& json, const motion::MultilevelClip& clip);

// The text form: level counts per joint, most first, and the multilevel fit's totals.
void print_multilevel_text(std::ostream& out, const motion::MultilevelClip& clip);

// Band-limited motion (all levels when `weights` is empty). Owns the clip.
std::unique_ptr<PoseSampler> make_multilevel_sampler(motion::MultilevelClip clip,
                                                     std::vector<double> weights);

// Bones that have channels, sorted by level count (most first, ties in skeleton order).
struct JointLevels {
  std::string bone;
  std::size_t levels = 0;
};
std::vector<JointLevels> joint_levels(const motion::MultilevelClip& clip);

}  // namespace mocap::cli
