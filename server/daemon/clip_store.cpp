#include "clip_store.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "clip_messages.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/synth.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::daemon {
namespace {

// What a SKELETON can carry (SPEC.md 5.7): bone_count and the QUERY/SUBSCRIBE bone indices are
// u16, names are strs. A skeleton over these is refused while its file is read.
motion::AsfReadOptions served_skeleton_limits() {
  return {.max_bones = kMaxServedBones,
          .max_name_bytes = 0xFFFF,
          .limit_reason =
              "what mocapd can serve: SKELETON's bone_count is a u16 and its names "
              "are at most 65535 bytes, protocol/SPEC.md 5.7",
          .max_depth = kMaxServedDepth};
}

// Encodes `body` as a frame and returns its payload size; EncodeError when it cannot go out.
std::size_t encoded_payload_size(protocol::Body body) {
  std::vector<std::byte> frame;
  protocol::encode(protocol::Message{1, std::move(body)}, frame);
  return frame.size() - protocol::kHeaderSize;
}

// Accepted means servable: the SKELETON answer for this clip must encode. The parser already
// bounded bone count and names; this also catches a skeleton too large for one payload.
void check_skeleton_servable(const ClipSpec& spec, const motion::AsfSkeleton& asf) {
  try {
    encoded_payload_size(skeleton_message(spec.name, asf));
  } catch (const protocol::EncodeError& e) {
    const std::filesystem::path& file = spec.retarget.empty() ? spec.skeleton : spec.retarget;
    throw std::runtime_error(
        fmt::format("{}: the skeleton cannot be served: {}", file.string(), e.what()));
  }
}

// The whole set's CLIPS answer and clip STATS entries must fit one payload each; STATS keeps
// kStatsReserveBytes for the server's own keys and the rig's.
void check_set_servable(const ClipSet& set) {
  std::size_t clips_size = 0;
  try {
    clips_size = encoded_payload_size(clip_list(set));
  } catch (const protocol::EncodeError& e) {
    throw std::runtime_error(fmt::format("the clip list cannot be served: {}", e.what()));
  }
  protocol::StatsReply stats;
  for (const auto& clip : set.clips()) append_clip_stats(*clip, stats.entries);
  std::size_t stats_size = 0;
  try {
    stats_size = encoded_payload_size(std::move(stats));
  } catch (const protocol::EncodeError& e) {
    throw std::runtime_error(
        fmt::format("the clips' STATS entries cannot be served: {}", e.what()));
  }
  if (stats_size > protocol::kMaxPayloadSize - kStatsReserveBytes)
    throw std::runtime_error(fmt::format(
        "the clips' STATS entries take {} bytes, above the {} a STATS_REPLY leaves for them ({} "
        "byte payload limit less {} for the other keys): serve fewer clips or shorter names",
        stats_size, protocol::kMaxPayloadSize - kStatsReserveBytes, protocol::kMaxPayloadSize,
        kStatsReserveBytes));
  spdlog::debug("clip list {} bytes, clip STATS entries {} bytes", clips_size, stats_size);
}

// Fitted angles are unwrapped, so a difference of a whole turn means no error.
double channel_difference(double fitted, double raw, bool angle, double turn) {
  double difference = fitted - raw;
  if (angle) difference = std::remainder(difference, turn);
  return std::abs(difference);
}

struct FitErrors {
  double rms = 0.0;
  double max = 0.0;
};

// The LIST_CLIPS figures (SPEC.md: channel units, over all channels and frames).
FitErrors measure_fit_errors(const motion::Skeleton& skeleton, const motion::RawClip& raw,
                             const motion::FittedClip& fitted) {
  const double turn =
      raw.angle_unit() == motion::AngleUnit::degrees ? 360.0 : 2.0 * std::numbers::pi;
  const std::span<const motion::Dof> dofs = skeleton.channel_dofs();
  std::vector<double> raw_values(raw.channel_count());
  std::vector<double> fitted_values(fitted.channel_count());
  FitErrors errors;
  double sum_of_squares = 0.0;
  std::size_t count = 0;
  for (std::size_t frame = 0; frame < raw.frame_count(); ++frame) {
    const double time = raw.frame_time(frame);
    const motion::RawDofSampleJob raw_job{.clip = &raw, .time = time, .output = raw_values};
    const motion::FittedDofSampleJob fit_job{
        .clip = &fitted, .time = time, .output = fitted_values};
    if (!raw_job.Run() || !fit_job.Run())
      throw std::logic_error("dof sampling rejected a clip it was built from");
    for (std::size_t c = 0; c < raw_values.size(); ++c) {
      const double difference =
          channel_difference(fitted_values[c], raw_values[c], motion::is_angle(dofs[c]), turn);
      errors.max = std::max(errors.max, difference);
      sum_of_squares += difference * difference;
      ++count;
    }
  }
  errors.rms = count == 0 ? 0.0 : std::sqrt(sum_of_squares / static_cast<double>(count));
  return errors;
}

std::optional<motion::LoopClip> build_loop(const motion::Skeleton& skeleton,
                                           const motion::RawClip& raw, const LoopChoice& choice,
                                           std::string& unavailable) {
  switch (choice.kind) {
    case LoopChoice::Kind::off:
      unavailable = "loop = \"off\" in its configuration";
      return std::nullopt;
    case LoopChoice::Kind::automatic:
      return motion::build_loop_clip(skeleton, raw, motion::LoopSettings{});
    case LoopChoice::Kind::window:
      return motion::build_loop_clip(skeleton, raw, choice.start_frame, choice.end_frame,
                                     motion::LoopSettings{});
  }
  return std::nullopt;
}

// Key `retarget`: replaces the skeleton and motion by the retargeted ones. A target that does
// not fit is reported at the key.
void retarget_clip(const ClipSpec& spec, motion::AsfSkeleton& asf, motion::AmcMotion& amc) {
  motion::AsfSkeleton target;
  motion::RetargetResult result;
  try {
    target = motion::read_asf_file(spec.retarget, served_skeleton_limits());
    motion::RetargetOptions options;
    options.fps = spec.fps;
    result = motion::retarget(asf, amc, target, options);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot retarget onto {}: {}", spec.retarget_origin,
                                         spec.retarget.string(), e.what()));
  }
  double slide_before = 0.0, slide_after = 0.0;
  std::size_t unreachable = 0;
  for (const motion::ContactReport& report : result.reports) {
    slide_before = std::max(slide_before, report.slide_before);
    slide_after = std::max(slide_after, report.slide_after);
    unreachable += report.unreachable_frames.size();
  }
  spdlog::info(
      "clip \"{}\": retargeted onto {} (root scale {:.4f}): {} contacts, foot slide {:.4g} -> "
      "{:.4g} units, {} unreachable frames",
      spec.name, spec.retarget.string(), result.root_scale, result.reports.size(), slide_before,
      slide_after, unreachable);
  asf = std::move(target);
  amc = std::move(result.motion);
}

// A one-frame clip has nothing to fit between frames: fit mode serves its pose from the fit of
// that frame held for one frame period (a constant spline). Fit-mode times are clamped to the
// raw clip's duration, 0 here, so only that pose is ever sampled.
motion::FittedClip fit_served_clip(const motion::Skeleton& skeleton, const motion::RawClip& raw,
                                   const motion::AmcMotion& motion, double tolerance) {
  const motion::FitSettings settings{.tolerance = tolerance};
  if (raw.frame_count() > 1) return motion::fit_clip(skeleton, raw, settings);
  motion::AmcMotion held = motion;
  held.values.insert(held.values.end(), motion.values.begin(), motion.values.end());
  held.frame_count = 2;
  return motion::fit_clip(skeleton, motion::RawClip(skeleton, held, raw.fps()), settings);
}

}  // namespace

LoadedClip::LoadedClip(std::string clip_name, motion::AsfSkeleton asf_skeleton,
                       const motion::AmcMotion& motion, double fps, const ClipBuildOptions& options)
    : name(std::move(clip_name)),
      asf(std::move(asf_skeleton)),
      skeleton(asf),
      raw(skeleton, motion, fps),
      fitted(fit_served_clip(skeleton, raw, motion, options.fit_tolerance)) {
  const motion::FitReport& fit = fitted.report();
  const FitErrors errors = measure_fit_errors(skeleton, raw, fitted);
  fit_rms_error = errors.rms;
  fit_max_error = errors.max;
  spdlog::info(
      "clip \"{}\": fit within {} units: max tip error {:.5f}, rms {:.5f}; {} control points for "
      "{} raw values ({:.1f}%); channel error max {:.5f}, rms {:.5f}",
      name, fit.tolerance, fit.max_tip_error, fit.rms_tip_error, fit.control_points, fit.raw_values,
      fit.raw_values == 0
          ? 0.0
          : 100.0 * static_cast<double>(fit.control_points) / static_cast<double>(fit.raw_values),
      fit_max_error, fit_rms_error);
  // A clip that does not loop (a single step, a turn on the spot...) still serves raw and fit.
  try {
    if (raw.frame_count() == 1 && options.loop.kind != LoopChoice::Kind::off)
      loop_unavailable = "a one-frame clip has no cycle to loop";
    else
      loop = build_loop(skeleton, raw, options.loop, loop_unavailable);
  } catch (const std::exception& e) {
    loop_unavailable = e.what();
  }
  if (loop) {
    const motion::LoopReport& report = loop->report();
    spdlog::info(
        "clip \"{}\": loop frames {}..{}, period {:.4f} s, stride ({:.3f}, {:.3f}, {:.3f}), yaw "
        "{:.2f} deg/cycle, score {:.4f}",
        name, report.start_frame, report.end_frame, report.period_s, report.stride.x,
        report.stride.y, report.stride.z, report.yaw_per_cycle_deg, report.score);
  } else if (options.loop.kind != LoopChoice::Kind::off) {
    spdlog::warn("clip \"{}\": no loop, loop requests will be refused: {}", name, loop_unavailable);
  }
}

ClipSet::ClipSet(std::vector<std::shared_ptr<const LoadedClip>> clips) : clips_(std::move(clips)) {}

std::shared_ptr<const LoadedClip> ClipSet::find(std::string_view name) const noexcept {
  const auto* clip = lookup(name);
  return clip ? *clip : nullptr;
}

const std::shared_ptr<const LoadedClip>* ClipSet::lookup(std::string_view name) const noexcept {
  for (const auto& clip : clips_)
    if (clip->name == name) return &clip;
  return nullptr;
}

std::shared_ptr<const LoadedClip> make_demo_clip() {
  motion::AsfSkeleton skeleton = motion::make_synthetic_skeleton();
  const double seconds = 4.0 * motion::synth_stride_seconds(motion::SynthKind::run);
  const motion::AmcMotion motion =
      motion::make_synthetic_motion(skeleton, motion::SynthKind::run, seconds, 120.0);
  return std::make_shared<const LoadedClip>(std::string(kDemoClipName), std::move(skeleton), motion,
                                            120.0, ClipBuildOptions{});
}

std::shared_ptr<const ClipSet> build_clip_set(const std::vector<ClipSpec>& specs) {
  const auto started = std::chrono::steady_clock::now();
  std::vector<std::shared_ptr<const LoadedClip>> clips;
  if (specs.empty()) clips.push_back(make_demo_clip());
  // Names first: they are cheap to check and end up in every LIST_CLIPS and STATS answer.
  for (const ClipSpec& spec : specs)
    if (const auto problem = clip_name_problem(spec.name))
      throw std::runtime_error(fmt::format("clip \"{}\" (declared at {}): name {}",
                                           printable_text(spec.name.substr(0, 64)), spec.origin,
                                           *problem));
  for (const ClipSpec& spec : specs) {
    try {
      motion::AsfSkeleton asf = motion::read_asf_file(spec.skeleton, served_skeleton_limits());
      motion::AmcMotion amc = motion::read_amc_file(spec.motion, asf);
      if (!spec.retarget.empty()) retarget_clip(spec, asf, amc);
      check_skeleton_servable(spec, asf);
      clips.push_back(std::make_shared<const LoadedClip>(
          spec.name, std::move(asf), amc, spec.fps,
          ClipBuildOptions{.fit_tolerance = spec.fit_tolerance, .loop = spec.loop}));
    } catch (const std::exception& e) {
      throw std::runtime_error(
          fmt::format("clip \"{}\" (declared at {}): {}", spec.name, spec.origin, e.what()));
    }
  }
  auto set = std::make_shared<const ClipSet>(std::move(clips));
  check_set_servable(*set);
  spdlog::info("loaded {} clip(s) (parse, fit, loop) in {:.3f} s", set->clips().size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  return set;
}

}  // namespace mocap::daemon
