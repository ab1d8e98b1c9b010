#include "multilevel_cli.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "command.hpp"
#include "number_list.hpp"

namespace mocap::cli {

namespace {

constexpr std::size_t kMaxLevel = 64;

std::size_t parse_level(std::string_view text, const std::string& item) {
  std::size_t level = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), level);
  if (error != std::errc() || end != text.data() + text.size() || text.empty() ||
      level >= kMaxLevel)
    throw UsageError("--levels: '" + item + "' is not a level number in [0, " +
                     std::to_string(kMaxLevel - 1) + "] or a range A-B (e.g. 0-2)");
  return level;
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

class MultilevelPoseSampler final : public PoseSampler {
 public:
  MultilevelPoseSampler(motion::MultilevelClip clip, std::vector<double> weights)
      : clip_(std::move(clip)),
        weights_(std::move(weights)),
        local_(clip_.bone_count()),
        world_(clip_.bone_count()) {}
  double begin_time() const override { return 0.0; }
  double end_time() const override { return clip_.duration(); }
  std::span<const motion::WorldPose> sample(double time) override {
    if (!motion::MultilevelSampleJob{&clip_, time, weights_, local_}.Run() ||
        !motion::LocalToWorldJob{&clip_.skeleton(), local_, world_}.Run())
      throw std::runtime_error("multilevel sampling failed at t = " + format_double(time));
    return world_;
  }

 private:
  motion::MultilevelClip clip_;
  std::vector<double> weights_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::WorldPose> world_;
};

}  // namespace

motion::MultilevelClip fit_loaded_multilevel(const motion::Clip& clip, double tolerance) {
  try {
    return motion::fit_multilevel_clip(clip.skeleton, clip.raw,
                                       motion::MultilevelClipSettings{.tolerance = tolerance});
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.origin.motion_file + ": cannot fit multilevel splines: " + e.what());
  }
}

std::optional<std::vector<double>> parse_level_selection(const std::string& levels,
                                                         const std::string& weights) {
  if (!levels.empty() && !weights.empty())
    throw UsageError("--levels and --level-weights: give one or the other");
  if (!weights.empty()) {
    std::vector<double> w = parse_number_list(weights, "--level-weights");
    if (w.size() > kMaxLevel)
      throw UsageError("--level-weights: at most " + std::to_string(kMaxLevel) + " weights");
    return w;
  }
  if (levels.empty()) return std::nullopt;
  std::vector<double> w;
  std::size_t begin = 0;
  while (begin <= levels.size()) {
    const std::size_t end = std::min(levels.find(',', begin), levels.size());
    const std::string item(trimmed(std::string_view(levels).substr(begin, end - begin)));
    const std::size_t dash = item.find('-');
    const std::size_t lo =
        parse_level(dash == std::string::npos ? item : item.substr(0, dash), item);
    const std::size_t hi =
        dash == std::string::npos ? lo : parse_level(item.substr(dash + 1), item);
    if (hi < lo) throw UsageError("--levels: range '" + item + "' runs backwards");
    if (w.size() <= hi) w.resize(hi + 1, 0.0);
    for (std::size_t k = lo; k <= hi; ++k) w[k] = 1.0;
    begin = end + 1;
  }
  return w;
}

std::vector<JointLevels> joint_levels(const motion::MultilevelClip& clip) {
  const motion::Skeleton& skeleton = clip.skeleton();
  std::vector<JointLevels> joints;
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (skeleton.bone(b).channel_count > 0)
      joints.push_back({skeleton.bone_name(b), clip.report().bone_levels[b]});
  std::stable_sort(joints.begin(), joints.end(),
                   [](const JointLevels& a, const JointLevels& b) { return a.levels > b.levels; });
  return joints;
}

void write_multilevel_summary(JsonWriter& json, const motion::MultilevelClip& clip) {
  const motion::MultilevelFitReport& r = clip.report();
  const std::vector<JointLevels> joints = joint_levels(clip);
  json.key("multilevel").begin_object();
  json.key("coarse_control_points").value(static_cast<std::uint64_t>(r.coarse_control_points));
  json.key("max_error").value(r.max_tip_error);
  json.key("rms_error").value(r.rms_tip_error);
  json.key("control_points").value(static_cast<std::uint64_t>(r.control_points));
  json.key("rounds").value(static_cast<std::uint64_t>(r.rounds));
  json.key("joints").begin_array();
  for (const JointLevels& j : joints) {
    json.begin_object();
    json.key("bone").value(j.bone);
    json.key("levels").value(static_cast<std::uint64_t>(j.levels));
    json.end_object();
  }
  json.end_array();
  const auto names_with = [&](std::size_t levels) {
    json.begin_array();
    for (const JointLevels& j : joints)
      if (j.levels == levels) json.value(j.bone);
    json.end_array();
  };
  json.key("most_levels");
  names_with(joints.empty() ? 0 : joints.front().levels);
  json.key("fewest_levels");
  names_with(joints.empty() ? 0 : joints.back().levels);
  json.end_object();
}

void print_multilevel_text(std::ostream& out, const motion::MultilevelClip& clip) {
  const motion::MultilevelFitReport& r = clip.report();
  out << "multilevel: level 0 has " << r.coarse_control_points << " control points, each level "
      << "halves the spacing; world error max " << format_double(r.max_tip_error) << ", rms "
      << format_double(r.rms_tip_error) << "; " << r.control_points << " control points\n"
      << "levels per joint:";
  for (const JointLevels& j : joint_levels(clip)) out << ' ' << j.bone << '=' << j.levels;
  out << '\n';
}

std::unique_ptr<PoseSampler> make_multilevel_sampler(motion::MultilevelClip clip,
                                                     std::vector<double> weights) {
  return std::make_unique<MultilevelPoseSampler>(std::move(clip), std::move(weights));
}

}  // namespace mocap::cli
