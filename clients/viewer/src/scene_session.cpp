#include "scene_session.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "tracking_camera.hpp"

namespace mocap::viewer {

namespace {

constexpr int kFramesPerQuery = 1000;  // raw frames fetched per QUERY (keeps replies small)

std::vector<glm::dvec3> root_and_tips(const PoseFrame& pose) {
  std::vector<glm::dvec3> out;
  out.reserve(pose.tips.size() + 1);
  if (!pose.origins.empty()) out.push_back(pose.origins[0]);
  out.insert(out.end(), pose.tips.begin(), pose.tips.end());
  return out;
}

void shift_pose(PoseFrame& pose, const glm::dvec3& offset) {
  for (glm::dvec3& origin : pose.origins) origin += offset;
  for (glm::dvec3& tip : pose.tips) tip += offset;
}

// Foot points a trail follows: the first and last of each chain of foot points (ankle and
// toe tip on a CMU skeleton), not every joint in between.
std::vector<int> trail_bones(const ShownClip& clip) {
  const auto in_set = [&](int bone) {
    return std::binary_search(clip.foot_bones.begin(), clip.foot_bones.end(), bone);
  };
  std::vector<int> out;
  for (const int bone : clip.foot_bones) {
    bool has_child_in_set = false;
    for (std::size_t b = 0; b < clip.skeleton.bones.size(); ++b)
      if (clip.skeleton.bones[b].parent == bone && in_set(static_cast<int>(b)))
        has_child_in_set = true;
    const bool parent_in_set = in_set(clip.skeleton.bones[static_cast<std::size_t>(bone)].parent);
    if (!has_child_in_set || !parent_in_set) out.push_back(bone);
  }
  return out;
}

}  // namespace

SceneSession::SceneSession(PoseSource& source, const ViewerOptions& options)
    : source_(source), options_(options), trail_history_(options.trails_s) {
  main_ = load_clip("--clip", options.clip, options.mode, options.mode.has_value(), options.time,
                    first_pose_);
  scale_ = scale_for(first_pose_);
  scale_.ground_height =
      static_cast<float>(options.floor_height ? *options.floor_height : lowest_raw_point());
  if (!options.compare.empty()) {
    PoseFrame compare_first;
    compare_ = load_clip("--compare", options.compare, main_.choice.mode, false, options.time,
                         compare_first);
    if (options.compare_layout == CompareLayout::side) {
      // To the right of the default cameras' view (both look at the side of the heading).
      const double heading = heading_of(first_pose_.rotations.at(0), 0.0);
      compare_offset_ = glm::dvec3(-std::sin(heading), 0.0, -std::cos(heading)) *
                        static_cast<double>(scale_.height());
    }
  }
}

ShownClip SceneSession::load_clip(const std::string& flag, const std::string& name,
                                  std::optional<SampleMode> mode, bool mode_explicit, double time,
                                  PoseFrame& first_pose) {
  const std::vector<ClipSummary> clips = source_.clips();
  ShownClip shown;
  if (!mode_explicit && mode) {
    // The compare clip follows the main clip's mode where it can: fit when it has no loop.
    const ClipSummary summary = choose_clip(clips, name, std::nullopt, flag).clip;
    if (*mode == SampleMode::loop && !summary.has_loop) mode = SampleMode::fit;
  }
  shown.choice = choose_clip(clips, name, mode, flag);
  shown.skeleton = source_.skeleton(shown.choice.clip.name);
  first_pose = first_pose_with_fallback(source_, shown.choice, mode_explicit, time);
  if (first_pose.tips.size() != shown.skeleton.bones.size())
    throw std::runtime_error("clip \"" + shown.choice.clip.name + "\": pose has " +
                             std::to_string(first_pose.tips.size()) + " bones, skeleton " +
                             std::to_string(shown.skeleton.bones.size()));
  shown.sides = body_sides(shown.skeleton);
  shown.foot_bones = foot_point_bones(shown.skeleton);
  return shown;
}

std::vector<PoseFrame> SceneSession::raw_frames(int first, int count) {
  const ClipSummary& clip = main_.choice.clip;
  std::vector<PoseFrame> out;
  if (!(clip.fps > 0.0) || count <= 0)
    return source_.poses(clip.name, SampleMode::raw, std::array<double, 1>{0.0});
  for (int start = first; start < first + count; start += kFramesPerQuery) {
    std::vector<double> times;
    for (int f = start; f < std::min(first + count, start + kFramesPerQuery); ++f)
      times.push_back(f / clip.fps);
    std::vector<PoseFrame> chunk = source_.poses(clip.name, SampleMode::raw, times);
    out.insert(out.end(), std::make_move_iterator(chunk.begin()),
               std::make_move_iterator(chunk.end()));
  }
  return out;
}

double SceneSession::lowest_raw_point() {
  double low = std::numeric_limits<double>::infinity();
  for (const PoseFrame& frame : raw_frames(0, main_.choice.clip.frame_count))
    for (const glm::dvec3& point : root_and_tips(frame)) low = std::min(low, point.y);
  return std::isfinite(low) ? low : static_cast<double>(scale_.ground_height);
}

std::optional<PoseFrame> SceneSession::loop_ghost(double time) {
  const ClipSummary& clip = main_.choice.clip;
  if (!clip.loop_window) return source_.poses(clip.name, SampleMode::raw, std::array{time}).at(0);
  const LoopPhase phase = loop_phase(time, clip.loop_period_s);
  const std::optional<double> raw_time =
      loop_source_time(*clip.loop_window, clip.fps, phase.phase_s);
  if (!raw_time) return std::nullopt;
  const PoseFrame raw = source_.poses(clip.name, SampleMode::raw, std::array{*raw_time}).at(0);
  if (!loop_origin_)
    loop_origin_ = source_.roots(clip.name, SampleMode::loop, std::array{0.0}).at(0).position;
  auto found = cycle_origins_.find(phase.cycle);
  if (found == cycle_origins_.end()) {
    if (cycle_origins_.size() > 64) cycle_origins_.clear();
    const double cycle_start = static_cast<double>(phase.cycle) * clip.loop_period_s;
    found =
        cycle_origins_
            .emplace(
                phase.cycle,
                source_.roots(clip.name, SampleMode::loop, std::array{cycle_start}).at(0).position)
            .first;
  }
  return move_onto_cycle(raw, *loop_origin_, found->second, phase.cycle,
                         clip.loop_yaw_per_cycle_rad);
}

double SceneSession::compare_time(double time, SampleMode mode, SampleMode compare_mode) const {
  // A loop runs on for ever; a compare clip without one repeats, as the playback clock does.
  const double duration = compare_->choice.clip.duration_s;
  if (mode == SampleMode::loop && compare_mode != SampleMode::loop && duration > 0.0) {
    const double wrapped = std::fmod(time, duration);
    return wrapped < 0.0 ? wrapped + duration : wrapped;
  }
  return time;
}

std::vector<TrailDraw> SceneSession::trails(double time, SampleMode mode, const PoseFrame& pose) {
  if (!trail_history_.enabled()) return {};
  if (trail_mode_ != mode) {
    trail_history_.clear();
    trail_mode_ = mode;
  }
  const std::vector<int> bones = trail_bones(main_);
  const auto points_of = [&](const PoseFrame& frame) {
    std::vector<glm::dvec3> points{frame.origins.at(0)};
    for (const int bone : bones) points.push_back(frame.tips.at(static_cast<std::size_t>(bone)));
    return points;
  };
  const double earliest = mode == SampleMode::loop ? -std::numeric_limits<double>::infinity() : 0.0;
  const std::vector<double> missing = trail_history_.missing_times(time, earliest);
  if (!missing.empty()) {
    const std::vector<PoseFrame> frames = source_.poses(main_.choice.clip.name, mode, missing);
    for (std::size_t i = 0; i < frames.size(); ++i)
      trail_history_.add(missing[i], points_of(frames[i]));
  }
  const std::vector<std::vector<glm::vec3>> paths = trail_history_.paths(points_of(pose));
  std::vector<TrailDraw> out;
  for (std::size_t p = 0; p < paths.size(); ++p) {
    const BodySide side =
        p == 0 ? BodySide::centre : main_.sides.at(static_cast<std::size_t>(bones[p - 1]));
    const glm::vec3 colour = side == BodySide::left    ? kMainPalette.left
                             : side == BodySide::right ? kMainPalette.right
                                                       : glm::vec3(0.95f, 0.92f, 0.85f);
    out.push_back({paths[p], colour});
  }
  return out;
}

FrameScene SceneSession::sample(double time, SampleMode mode, bool ghost) {
  const ClipSummary& clip = main_.choice.clip;
  const std::array<double, 1> times{time};
  FrameScene frame;
  frame.pose = source_.poses(clip.name, mode, times).at(0);
  if (ghost && mode == SampleMode::loop)
    frame.ghost = loop_ghost(time);
  else if (ghost && mode != SampleMode::raw)
    frame.ghost = source_.poses(clip.name, SampleMode::raw, times).at(0);
  if (compare_) {
    SampleMode compare_mode = mode;
    if (compare_->choice.mode == SampleMode::raw) compare_mode = SampleMode::raw;
    if (compare_mode == SampleMode::loop && !compare_->choice.clip.has_loop)
      compare_mode = SampleMode::fit;
    const std::array<double, 1> compare_times{compare_time(time, mode, compare_mode)};
    frame.compare = source_.poses(compare_->choice.clip.name, compare_mode, compare_times).at(0);
    shift_pose(*frame.compare, compare_offset_);
    frame.hud.compare = compare_->choice.clip.name + " (" + sample_mode_name(compare_mode) + ", " +
                        (options_.compare_layout == CompareLayout::side ? "beside" : "overlaid") +
                        ")";
  }
  frame.trails = trails(time, mode, frame.pose);

  HudInfo& hud = frame.hud;
  hud.clip = clip.name;
  hud.mode = mode;
  hud.time_s = time;
  hud.fps = clip.fps;
  hud.frame_count = clip.frame_count;
  hud.ghost = frame.ghost.has_value();
  if (mode == SampleMode::loop) {
    const LoopPhase phase = loop_phase(time, clip.loop_period_s);
    hud.cycle = phase.cycle;
    hud.phase_s = phase.phase_s;
    if (clip.loop_window) {
      hud.source_frame = loop_source_frame(*clip.loop_window, clip.fps, phase.phase_s);
      hud.in_transition = !hud.source_frame;
    }
  }
  return frame;
}

SceneContents SceneSession::contents(const FrameScene& frame) const {
  SceneContents out;
  out.figures.push_back({&frame.pose, &main_.sides, kMainPalette});
  const auto add_contacts = [&](const PoseFrame& pose, const ShownClip& clip) {
    for (const int bone : clip.foot_bones)
      out.foot_points.emplace_back(pose.tips.at(static_cast<std::size_t>(bone)));
    out.root_points.emplace_back(pose.origins.at(0));
  };
  add_contacts(frame.pose, main_);
  if (frame.compare && compare_) {
    const bool overlaid = options_.compare_layout == CompareLayout::overlay;
    out.figures.push_back(
        {&*frame.compare, &compare_->sides, kComparePalette, overlaid ? 0.55f : 1.0f});
    add_contacts(*frame.compare, *compare_);
  }
  out.ghost = frame.ghost ? &*frame.ghost : nullptr;
  out.trails = frame.trails;
  out.floor_tolerance = 0.002f * scale_.height();
  return out;
}

}  // namespace mocap::viewer
