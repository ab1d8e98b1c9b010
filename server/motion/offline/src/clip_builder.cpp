#include "mocap/motion/clip_builder.hpp"

#include "mocap/motion/loop_action.hpp"
#include "mocap/motion/loop_transition.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <vector>

#include "mocap/motion/bvh.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/loop_search.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion {
namespace {

constexpr const char* kDemoSource = "<demo>";

// Fitted angles are unwrapped, so a difference of a whole turn means no error.
double channel_difference(double fitted, double raw, bool angle, double turn) {
  double difference = fitted - raw;
  if (angle) difference = std::remainder(difference, turn);
  return std::abs(difference);
}

FitErrors measure_fit_errors(const Skeleton& skeleton, const RawClip& raw,
                             const FittedClip& fitted) {
  const double turn = raw.angle_unit() == AngleUnit::degrees ? 360.0 : 2.0 * std::numbers::pi;
  const std::span<const Dof> dofs = skeleton.channel_dofs();
  std::vector<double> raw_values(raw.channel_count());
  std::vector<double> fitted_values(fitted.channel_count());
  FitErrors errors;
  double sum_of_squares = 0.0;
  std::size_t count = 0;
  for (std::size_t frame = 0; frame < raw.frame_count(); ++frame) {
    const double time = raw.frame_time(frame);
    const RawDofSampleJob raw_job{.clip = &raw, .time = time, .output = raw_values};
    const FittedDofSampleJob fit_job{.clip = &fitted, .time = time, .output = fitted_values};
    if (!raw_job.Run() || !fit_job.Run())
      throw std::logic_error("dof sampling rejected a clip it was built from");
    for (std::size_t c = 0; c < raw_values.size(); ++c) {
      const double difference =
          channel_difference(fitted_values[c], raw_values[c], is_angle(dofs[c]), turn);
      errors.max = std::max(errors.max, difference);
      sum_of_squares += difference * difference;
      ++count;
    }
  }
  errors.rms = count == 0 ? 0.0 : std::sqrt(sum_of_squares / static_cast<double>(count));
  return errors;
}

// The raw frames as an AmcMotion, the first one twice when `hold` (a one-frame clip held for one
// frame period).
AmcMotion motion_of(const Skeleton& skeleton, const RawClip& raw, bool hold) {
  AmcMotion motion;
  motion.angle = raw.angle_unit();
  motion.channel_offset.assign(skeleton.channel_offsets().begin(),
                               skeleton.channel_offsets().end());
  motion.frame_count = raw.frame_count();
  motion.channels_per_frame = raw.channel_count();
  for (std::size_t frame = 0; frame < raw.frame_count(); ++frame) {
    const std::span<const double> values = raw.frame_channels(frame);
    motion.values.insert(motion.values.end(), values.begin(), values.end());
  }
  if (hold) {
    motion.values.insert(motion.values.end(), motion.values.begin(), motion.values.end());
    motion.frame_count *= 2;
  }
  return motion;
}

FittedClip fit_raw(const Skeleton& skeleton, const RawClip& raw, const FitChoice& fit,
                   const ProgressCallback& progress) {
  const FitSettings settings{.tolerance = fit.tolerance, .fps = raw.fps()};
  if (raw.frame_count() > 1 || !fit.hold_single_frame)
    return fit_clip(skeleton, raw, settings, progress);
  return fit_clip(skeleton, RawClip(skeleton, motion_of(skeleton, raw, true), raw.fps()), settings,
                  progress);
}

std::string format_ratio(double ratio) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", ratio);
  return text;
}

LoopClip build_loop(const Clip& clip, const LoopBuild& loop, const ProgressCallback& progress) {
  LoopWindow window;
  try {
    window = choose_loop_window(clip.skeleton, clip.raw, loop.choice, loop.settings.search, {},
                                progress);
  } catch (const ActionNotLoopableError& e) {
    // No recorded window shows the action: close the cycle through a synthesised transition.
    if (progress) progress({"loop: synthesising a transition", 0, 0, 0});
    return build_transition_loop(clip.asf, clip.skeleton, clip.raw, e.action(), loop.settings,
                                 "no recorded window holding the action closes");
  }
  if (progress) progress({"loop: building the loop", 0, 0, 0});
  LoopClip recorded = build_loop_clip(clip.skeleton, clip.raw, window, loop.settings);
  // A recorded window around the action can close (its score) and still jump at the seam more
  // than the clip changes from frame to frame: a transition between the stances may close it
  // better, and the calmer seam is kept.
  const LoopReport& report = recorded.report();
  if (loop.choice.kind != LoopChoice::Kind::automatic || !window.has_action ||
      !window.note.empty() || !(report.seam_ratio > 1.0))
    return recorded;
  try {
    if (progress) progress({"loop: synthesising a transition", 0, 0, 0});
    const std::string why = "the recorded window holding the action (frames " +
                            std::to_string(window.start_frame) + ".." +
                            std::to_string(window.end_frame) + ") jumps at its seam " +
                            format_ratio(report.seam_ratio) + "x the clip's median change";
    LoopClip synthesized =
        build_transition_loop(clip.asf, clip.skeleton, clip.raw,
                              detect_loop_action(clip.skeleton, clip.raw), loop.settings, why);
    if (synthesized.report().seam_ratio < report.seam_ratio) return synthesized;
  } catch (const std::runtime_error&) {
    // No stance to keep planted through a transition: the recorded window it is.
  }
  return recorded;
}

RetargetSummary summarize(const RetargetResult& result) {
  RetargetSummary summary;
  summary.root_scale = result.root_scale;
  summary.contacts = result.reports.size();
  for (const ContactReport& report : result.reports) {
    summary.max_slide_before = std::max(summary.max_slide_before, report.slide_before);
    summary.max_slide_after = std::max(summary.max_slide_after, report.slide_after);
    summary.unreachable_frames += report.unreachable_frames.size();
  }
  return summary;
}

// Frames B - A of the recorded window an automatic loop choice finds on `source`; none for
// another choice or when no recorded window holding the action closes.
std::optional<std::size_t> source_cycle_frames(const Clip& source, const LoopBuild& loop) {
  using Kind = LoopChoice::Kind;
  if (loop.choice.kind != Kind::automatic && loop.choice.kind != Kind::automatic_any)
    return std::nullopt;
  try {
    const LoopWindow window =
        choose_loop_window(source.skeleton, source.raw, loop.choice, loop.settings.search);
    return window.end_frame - window.start_frame;
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
}

}  // namespace

Clip ClipBuilder::from_motion(std::string name, AsfSkeleton asf, const AmcMotion& motion,
                              ClipOrigin origin) {
  Skeleton skeleton(asf);
  RawClip raw(skeleton, motion, origin.fps);
  return Clip{.name = std::move(name),
              .asf = std::move(asf),
              .skeleton = std::move(skeleton),
              .raw = std::move(raw),
              .fitted = std::nullopt,
              .fit_errors = {},
              .loop = std::nullopt,
              .loop_unavailable = "no loop was built",
              .origin = std::move(origin)};
}

void ClipBuilder::add_fit(Clip& clip, const FitChoice& fit, const ProgressCallback& progress) {
  clip.fitted.emplace(fit_raw(clip.skeleton, clip.raw, fit, progress));
  clip.fit_errors = measure_fit_errors(clip.skeleton, clip.raw, *clip.fitted);
  clip.origin.fit_tolerance = fit.tolerance;
}

void ClipBuilder::add_loop(Clip& clip, const LoopBuild& loop, const ProgressCallback& progress) {
  clip.origin.loop = loop.choice;
  clip.loop.reset();
  if (loop.choice.kind == LoopChoice::Kind::off) {
    clip.loop_unavailable = "loop = \"off\" in its configuration";
    return;
  }
  if (loop.required) {
    clip.loop.emplace(build_loop(clip, loop, progress));
    clip.loop_unavailable.clear();
    return;
  }
  // A clip that does not loop (a single step, a turn on the spot...) still plays raw and fit.
  if (clip.raw.frame_count() == 1) {
    clip.loop_unavailable = "a one-frame clip has no cycle to loop";
    return;
  }
  try {
    clip.loop.emplace(build_loop(clip, loop, progress));
    clip.loop_unavailable.clear();
  } catch (const std::exception& e) {
    clip.loop_unavailable = e.what();
  }
}

void ClipBuilder::add_retargeted_loop(Clip& clip, const Clip& source, const LoopBuild& loop,
                                      const ProgressCallback& progress) {
  if (const std::optional<std::size_t> cycle = source_cycle_frames(source, loop)) {
    LoopBuild same_cycle = loop;
    same_cycle.required = true;
    const double fps = clip.raw.fps();
    same_cycle.settings.search.min_cycle_seconds = (static_cast<double>(*cycle) - 0.5) / fps;
    same_cycle.settings.search.max_cycle_seconds = (static_cast<double>(*cycle) + 0.5) / fps;
    try {
      add_loop(clip, same_cycle, progress);
      if (!clip.loop->report().transition.synthesized) return;
    } catch (const std::exception&) {
      // No window of the source's length closes here: search them all below.
    }
  }
  add_loop(clip, loop, progress);
}

Clip ClipBuilder::build(const ProgressCallback& progress) const {
  const ClipSource& source = recipe_.source;
  const bool demo = source.skeleton_file.empty() && source.motion_file.empty();
  ClipOrigin origin;
  origin.skeleton_file = demo ? kDemoSource : source.skeleton_file.string();
  origin.motion_file = demo ? kDemoSource : source.motion_file.string();
  origin.fps = source.fps;
  AsfSkeleton asf;
  AmcMotion amc;
  if (demo) {
    asf = make_synthetic_skeleton();
    const double seconds = source.demo_strides * synth_stride_seconds(SynthKind::run);
    amc = make_synthetic_motion(asf, SynthKind::run, seconds, source.fps);
  } else if (is_bvh_path(source.motion_file)) {
    BvhMotion bvh =
        read_bvh_file(source.motion_file, BvhReadOptions{.limits = source.skeleton_limits});
    origin.skeleton_file = source.motion_file.string();
    origin.fps = bvh.fps();
    asf = std::move(bvh.skeleton);
    amc = std::move(bvh.motion);
  } else {
    asf = read_asf_file(source.skeleton_file, source.skeleton_limits);
    amc = read_amc_file(source.motion_file, asf);
  }
  std::optional<Clip> before_retarget;  // the source, whose cycle a retargeted loop keeps
  if (!source.retarget_target.empty()) {
    const LoopChoice::Kind loop = recipe_.loop.choice.kind;
    if (loop == LoopChoice::Kind::automatic || loop == LoopChoice::Kind::automatic_any)
      before_retarget.emplace(from_motion(source.name, asf, amc, origin));
    RetargetResult result;
    AsfSkeleton target;
    try {
      target = read_asf_file(source.retarget_target, source.skeleton_limits);
      RetargetOptions options = source.retarget;
      options.fps = origin.fps;
      result = retarget(asf, amc, target, options, progress);
    } catch (const std::exception& e) {
      throw RetargetError(e.what());
    }
    origin.retarget_target = source.retarget_target.string();
    origin.retarget = summarize(result);
    asf = std::move(target);
    amc = std::move(result.motion);
  }
  Clip clip = from_motion(source.name, std::move(asf), amc, std::move(origin));
  if (recipe_.fit) add_fit(clip, *recipe_.fit, progress);
  if (before_retarget)
    add_retargeted_loop(clip, *before_retarget, recipe_.loop, progress);
  else
    add_loop(clip, recipe_.loop, progress);
  return clip;
}

}  // namespace mocap::motion
