#include "mocap/motion/loop_action.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "heading_frame.hpp"
#include "loop_measure.hpp"
#include "loop_yaw.hpp"
#include "mocap/motion/pose.hpp"

namespace mocap::motion {
namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

std::string span_text(std::size_t first, std::size_t last) {
  return std::to_string(first) + ".." + std::to_string(last);
}

void check_options(const LoopActionOptions& options) {
  const auto check = [](double value, const char* name, bool zero_ok) {
    if (!std::isfinite(value) || value < 0.0 || (!zero_ok && value == 0.0))
      throw std::invalid_argument(std::string("loop action: ") + name + " must be finite and " +
                                  (zero_ok ? ">= 0" : "> 0") + ", got " + number(value));
  };
  check(options.speed_fraction, "speed_fraction", false);
  check(options.smoothing_seconds, "smoothing_seconds", true);
  check(options.min_peak_body_sizes_per_second, "min_peak_body_sizes_per_second", true);
  check(options.min_stance_seconds, "min_stance_seconds", true);
  check(options.repeat_fraction, "repeat_fraction", false);
  if (options.speed_fraction >= 1.0 || options.repeat_fraction > 1.0)
    throw std::invalid_argument("loop action: speed_fraction must be < 1 and repeat_fraction <= 1");
}

// Bones without children: the end effectors.
std::vector<std::size_t> end_effectors(const Skeleton& skeleton) {
  std::vector<bool> has_child(skeleton.bone_count(), false);
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (skeleton.bone(b).parent >= 0)
      has_child[static_cast<std::size_t>(skeleton.bone(b).parent)] = true;
  std::vector<std::size_t> out;
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (!has_child[b]) out.push_back(b);
  return out;
}

// End-effector points per frame in the root's heading frame (see loop_action.hpp).
std::vector<std::vector<glm::dvec3>> effector_points(const Skeleton& skeleton, const RawClip& clip,
                                                     const std::vector<std::size_t>& effectors) {
  std::vector<std::vector<glm::dvec3>> out(clip.frame_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  for (std::size_t f = 0; f < clip.frame_count(); ++f) {
    LocalToWorldJob{&skeleton, clip.frame_pose(f), world}.Run();
    const glm::dvec3 root = world[0].origin;
    const double heading = detail::split_heading(world[0].rotation).heading;
    const glm::dquat unturn(std::cos(-0.5 * heading), 0.0, std::sin(-0.5 * heading), 0.0);
    out[f].reserve(effectors.size());
    for (const std::size_t b : effectors) {
      const glm::dvec3 p = world[b].tip;
      out[f].push_back(unturn * glm::dvec3(p.x - root.x, p.y, p.z - root.z));
    }
  }
  return out;
}

struct RawSpeed {
  std::vector<double> speed;         // per frame, max over effectors
  std::vector<std::size_t> fastest;  // index into the effector list
};

RawSpeed raw_speed(const std::vector<std::vector<glm::dvec3>>& points, double fps) {
  const std::size_t frames = points.size();
  RawSpeed out{std::vector<double>(frames, 0.0), std::vector<std::size_t>(frames, 0)};
  for (std::size_t f = 0; f < frames; ++f) {
    const std::size_t before = f == 0 ? 0 : f - 1;
    const std::size_t after = f + 1 == frames ? f : f + 1;
    if (after == before) continue;
    const double rate = fps / static_cast<double>(after - before);
    for (std::size_t e = 0; e < points[f].size(); ++e) {
      const double v = glm::length(points[after][e] - points[before][e]) * rate;
      if (v > out.speed[f]) {
        out.speed[f] = v;
        out.fastest[f] = e;
      }
    }
  }
  return out;
}

std::vector<double> smoothed(const std::vector<double>& speed, double seconds, double fps) {
  const auto half = static_cast<std::size_t>(std::round(0.5 * seconds * fps));
  if (half == 0) return speed;
  std::vector<double> out(speed.size());
  for (std::size_t f = 0; f < speed.size(); ++f) {
    const std::size_t lo = f > half ? f - half : 0;
    const std::size_t hi = std::min(speed.size() - 1, f + half);
    double sum = 0.0;
    for (std::size_t k = lo; k <= hi; ++k) sum += speed[k];
    out[f] = sum / static_cast<double>(hi - lo + 1);
  }
  return out;
}

void check_clip(const Skeleton& skeleton, const RawClip& clip) {
  if (clip.bone_count() != skeleton.bone_count() ||
      clip.channel_count() != skeleton.channel_count())
    throw std::invalid_argument("loop action: the clip does not match the skeleton");
  if (clip.frame_count() < 3)
    throw std::invalid_argument("loop action: the clip has " + std::to_string(clip.frame_count()) +
                                " frames; speeds need at least 3");
}

std::string action_text(const LoopAction& action) {
  return "the action (end-effector speed over " + number(action.threshold) +
         " units/s) spans frames " + span_text(action.first_frame, action.last_frame) + ", peak " +
         number(action.peak_speed) + " units/s (" + action.peak_bone + ", frame " +
         std::to_string(action.peak_frame) + ")";
}

// For each frame a, the first frame f >= a whose speed reaches `limit` (size: none).
std::vector<std::size_t> next_reaching(const std::vector<double>& speed, double limit) {
  std::vector<std::size_t> out(speed.size() + 1, speed.size());
  for (std::size_t f = speed.size(); f-- > 0;) out[f] = speed[f] >= limit ? f : out[f + 1];
  return out;
}

// Less than min_stance_seconds of stance on both sides: a cyclic motion, all action.
bool fills_clip(const LoopAction& action, const LoopActionOptions& options, double fps) {
  const auto min_stance = static_cast<std::size_t>(std::round(options.min_stance_seconds * fps));
  return action.stance_before_frames() < min_stance && action.stance_after_frames() < min_stance;
}

LoopWindow with_action(LoopWindow window, const LoopAction& action, std::string warning,
                       std::string note = {}) {
  window.has_action = true;
  window.action_first = action.first_frame;
  window.action_last = action.last_frame;
  window.warning = std::move(warning);
  window.note = std::move(note);
  return window;
}

LoopWindow action_aware_window(const Skeleton& skeleton, const RawClip& clip,
                               const LoopSearchOptions& search, const LoopActionOptions& options,
                               const ProgressCallback& progress) {
  const LoopAction action = detect_loop_action(skeleton, clip, options);
  // A cyclic motion repeats its action in every cycle: the best window of all holds it, and
  // finding one that closes is no problem (a note, not a warning; find_loop_window throws
  // when none closes).
  if (fills_clip(action, options, clip.fps()))
    return with_action(find_loop_window(skeleton, clip, search, progress), action, "",
                       action_text(action) +
                           ", the whole clip, with no stance before or after "
                           "it: every window was searched (a cyclic motion repeats its action)");
  const double action_seconds =
      static_cast<double>(action.last_frame - action.first_frame) / clip.fps();
  if (search.max_cycle_seconds > 0.0 && search.max_cycle_seconds < action_seconds)
    throw std::invalid_argument("loop search: " + action_text(action) + ", " +
                                number(action_seconds) + " s, longer than max_cycle_seconds " +
                                number(search.max_cycle_seconds) +
                                ": no window can hold it (auto-any searches every window)");
  std::string holding_error;
  try {
    return with_action(find_loop_window(skeleton, clip, search, progress,
                                        [&](std::size_t a, std::size_t b) {
                                          return a <= action.first_frame && b >= action.last_frame;
                                        }),
                       action, "");
  } catch (const std::runtime_error& e) {
    holding_error = e.what();
  }
  // No window holding the whole action closes: one that repeats a part reaching nearly its
  // peak speed still shows it.
  const std::vector<std::size_t> next_fast =
      next_reaching(action.speed, options.repeat_fraction * action.peak_speed);
  try {
    const LoopWindow window =
        find_loop_window(skeleton, clip, search, progress,
                         [&](std::size_t a, std::size_t b) { return next_fast[a] <= b; });
    return with_action(window, action,
                       action_text(action) + "; no window holding all of it closes (" +
                           holding_error + "); this window repeats the part of it that reaches " +
                           number(options.repeat_fraction) + " of the peak speed");
  } catch (const std::runtime_error& e) {
    throw ActionNotLoopableError(
        "nothing loopable that shows the action: " + action_text(action) +
            "; windows holding it: " + holding_error + "; windows reaching " +
            number(options.repeat_fraction) + " of its peak speed: " + e.what() +
            " (--loop auto-any / loop = \"auto-any\" takes the best window of all, which may be an "
            "idle stance)",
        action);
  }
}

}  // namespace

std::vector<double> end_effector_speed(const Skeleton& skeleton, const RawClip& clip,
                                       double smoothing_seconds) {
  check_clip(skeleton, clip);
  const std::vector<std::size_t> effectors = end_effectors(skeleton);
  return smoothed(raw_speed(effector_points(skeleton, clip, effectors), clip.fps()).speed,
                  smoothing_seconds, clip.fps());
}

LoopAction detect_loop_action(const Skeleton& skeleton, const RawClip& clip,
                              const LoopActionOptions& options) {
  check_options(options);
  check_clip(skeleton, clip);
  const std::vector<std::size_t> effectors = end_effectors(skeleton);
  const RawSpeed raw = raw_speed(effector_points(skeleton, clip, effectors), clip.fps());
  LoopAction action;
  action.speed = smoothed(raw.speed, options.smoothing_seconds, clip.fps());
  {
    std::vector<std::vector<glm::dvec3>> joints(clip.frame_count());
    std::vector<WorldPose> world(skeleton.bone_count());
    for (std::size_t f = 0; f < clip.frame_count(); ++f)
      detail::world_joints(skeleton, clip.frame_pose(f), world, joints[f]);
    action.body_size = detail::body_size(joints);
  }
  const auto peak = std::max_element(action.speed.begin(), action.speed.end());
  action.peak_frame = static_cast<std::size_t>(peak - action.speed.begin());
  action.peak_speed = *peak;
  action.peak_bone = skeleton.bone_name(effectors[raw.fastest[action.peak_frame]]);
  const double floor = options.min_peak_body_sizes_per_second * action.body_size;
  if (!(action.peak_speed >= floor) || action.peak_speed == 0.0)
    throw std::runtime_error(
        "no detectable action: the fastest end effector moves at most " +
        number(action.peak_speed) + " units/s (" + action.peak_bone + ", frame " +
        std::to_string(action.peak_frame) + "), under the floor of " + number(floor) +
        " units/s (" + number(options.min_peak_body_sizes_per_second) + " body sizes of " +
        number(action.body_size) +
        " units per second): nothing to keep in a loop (a held pose or a still stance)");
  action.threshold = options.speed_fraction * action.peak_speed;
  action.first_frame = action.peak_frame;
  action.last_frame = action.peak_frame;
  for (std::size_t f = 0; f < action.speed.size(); ++f)
    if (action.speed[f] > action.threshold) {
      action.first_frame = std::min(action.first_frame, f);
      action.last_frame = std::max(action.last_frame, f);
    }
  return action;
}

LoopWindow choose_loop_window(const Skeleton& skeleton, const RawClip& clip,
                              const LoopChoice& choice, const LoopSearchOptions& search,
                              const LoopActionOptions& action, const ProgressCallback& progress) {
  switch (choice.kind) {
    case LoopChoice::Kind::off:
      throw std::invalid_argument("loop: no window for loop \"off\"");
    case LoopChoice::Kind::automatic_any:
      return find_loop_window(skeleton, clip, search, progress);
    case LoopChoice::Kind::automatic:
      return action_aware_window(skeleton, clip, search, action, progress);
    case LoopChoice::Kind::window:
      break;
  }
  LoopWindow window =
      score_loop_window(skeleton, clip, choice.start_frame, choice.end_frame, search);
  try {
    const LoopAction found = detect_loop_action(skeleton, clip, action);
    // A motion that is all action (a run) holds it in any cycle.
    const bool holds =
        fills_clip(found, action, clip.fps()) ||
        (window.start_frame <= found.first_frame && window.end_frame >= found.last_frame);
    window = with_action(window, found,
                         holds ? std::string()
                               : "the window " + span_text(window.start_frame, window.end_frame) +
                                     " does not hold all of the action: " + action_text(found));
  } catch (const std::runtime_error&) {
    // An explicit window needs no action: a clip without one loops as asked.
  }
  return window;
}

}  // namespace mocap::motion
