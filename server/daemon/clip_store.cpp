#include "clip_store.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "clip_messages.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_builder.hpp"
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
    const std::filesystem::path& file = !spec.retarget.empty()  ? spec.retarget
                                        : spec.skeleton.empty() ? spec.motion  // a BVH file
                                                                : spec.skeleton;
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

// What mocapd builds of every clip: the fit (a one-frame clip's frame held, so fit mode serves
// it: fit-mode times are clamped to the raw duration, 0 there) and a loop when one is found (a
// clip that does not loop still serves raw and fit).
motion::ClipRecipe served_recipe(motion::ClipSource source, double fit_tolerance,
                                 const motion::LoopChoice& loop) {
  motion::ClipRecipe recipe;
  recipe.source = std::move(source);
  recipe.fit = motion::FitChoice{.tolerance = fit_tolerance, .hold_single_frame = true};
  recipe.loop.choice = loop;
  recipe.loop.required = false;
  return recipe;
}

// `level`: info for a declared clip; debug for a [library] clip, whose thousands of reports
// would bury the rest of the log (its warnings stay warnings).
void log_built_clip(const motion::Clip& clip, spdlog::level::level_enum level) {
  if (const auto& retarget = clip.origin.retarget)
    spdlog::log(
        level,
        "clip \"{}\": retargeted onto {} (root scale {:.4f}): {} contacts, foot slide {:.4g} -> "
        "{:.4g} units, {} unreachable frames",
        clip.name, clip.origin.retarget_target, retarget->root_scale, retarget->contacts,
        retarget->max_slide_before, retarget->max_slide_after, retarget->unreachable_frames);
  const motion::FitReport& fit = clip.fitted->report();
  spdlog::log(
      level,
      "clip \"{}\": fit within {} units: max tip error {:.5f}, rms {:.5f}; {} control points for "
      "{} raw values ({:.1f}%); channel error max {:.5f}, rms {:.5f}",
      clip.name, fit.tolerance, fit.max_tip_error, fit.rms_tip_error, fit.control_points,
      fit.raw_values,
      fit.raw_values == 0
          ? 0.0
          : 100.0 * static_cast<double>(fit.control_points) / static_cast<double>(fit.raw_values),
      clip.fit_errors.max, clip.fit_errors.rms);
  if (clip.loop) {
    const motion::LoopReport& report = clip.loop->report();
    spdlog::log(
        level,
        "clip \"{}\": loop frames {}..{}, period {:.4f} s, stride ({:.3f}, {:.3f}, {:.3f}), yaw "
        "{:.2f} deg/cycle, score {:.4f}",
        clip.name, report.start_frame, report.end_frame, report.period_s, report.stride.x,
        report.stride.y, report.stride.z, report.yaw_per_cycle_deg, report.score);
    if (report.has_action)
      spdlog::log(level, "clip \"{}\": its action spans frames {}..{}", clip.name,
                  report.action_first, report.action_last);
    if (report.transition.synthesized)
      spdlog::log(
          level,
          "clip \"{}\": loop closes through a synthesised transition of {:.3f} s, planted foot "
          "slide {:.4g} units, seam ratio {:.3f}",
          clip.name, report.transition.seconds, report.transition.pivot_slide, report.seam_ratio);
    if (!report.note.empty()) spdlog::log(level, "clip \"{}\": loop: {}", clip.name, report.note);
    if (!report.warning.empty()) spdlog::warn("clip \"{}\": loop: {}", clip.name, report.warning);
  } else if (clip.origin.loop.kind != motion::LoopChoice::Kind::off) {
    spdlog::warn("clip \"{}\": no loop, loop requests will be refused: {}", clip.name,
                 clip.loop_unavailable);
  }
}

std::shared_ptr<const motion::Clip> build_served_clip(const ClipSpec& spec) {
  motion::ClipSource source;
  source.name = spec.name;
  source.skeleton_file = spec.skeleton;
  source.motion_file = spec.motion;
  source.fps = spec.fps;
  source.skeleton_limits = served_skeleton_limits();
  source.retarget_target = spec.retarget;
  source.retarget.floor_constraint = spec.retarget_floor;
  motion::Clip clip = [&] {
    try {
      return motion::ClipBuilder(served_recipe(std::move(source), spec.fit_tolerance, spec.loop))
          .build();
    } catch (const motion::RetargetError& e) {
      // Key `retarget`: a target that does not fit is reported at the key.
      throw std::runtime_error(fmt::format("{}: cannot retarget onto {}: {}", spec.retarget_origin,
                                           spec.retarget.string(), e.what()));
    }
  }();
  check_skeleton_servable(spec, clip.asf);
  log_built_clip(clip, spec.skip_on_error ? spdlog::level::debug : spdlog::level::info);
  return std::make_shared<const motion::Clip>(std::move(clip));
}

// One spec's build: the clip, or the error that stopped it (empty when it was never tried
// because an earlier fatal error ended the load).
struct BuildOutcome {
  std::shared_ptr<const motion::Clip> clip;
  std::string error;
};

unsigned load_thread_count(unsigned requested, std::size_t clips) {
  unsigned threads = requested != 0 ? requested : std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(clips, 1)));
}

// Builds every spec on a pool of threads taking the next spec in turn. A failure of a spec
// without skip_on_error stops the others taking new work: the load fails anyway.
std::vector<BuildOutcome> build_in_parallel(const std::vector<ClipSpec>& specs,
                                            unsigned requested_threads,
                                            const std::atomic<bool>& cancelled) {
  std::vector<BuildOutcome> outcomes(specs.size());
  if (specs.empty()) return outcomes;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex progress_mutex;
  std::condition_variable progress_changed;
  std::size_t finished = 0;  // guarded by progress_mutex
  const auto stopped = [&] {
    return failed.load(std::memory_order_relaxed) || cancelled.load(std::memory_order_relaxed);
  };
  const auto work = [&] {
    for (;;) {
      if (stopped()) return;
      const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= specs.size()) return;
      try {
        outcomes[i].clip = build_served_clip(specs[i]);
      } catch (const std::exception& e) {
        outcomes[i].error = e.what();
        if (!specs[i].skip_on_error) failed.store(true, std::memory_order_relaxed);
      } catch (...) {
        outcomes[i].error = "an exception that is not a std::exception";
        if (!specs[i].skip_on_error) failed.store(true, std::memory_order_relaxed);
      }
      const std::lock_guard lock(progress_mutex);
      ++finished;
      progress_changed.notify_one();
    }
  };
  const unsigned threads = load_thread_count(requested_threads, specs.size());
  std::vector<std::jthread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(work);
  // This thread reports progress each second while the pool works.
  const auto started = std::chrono::steady_clock::now();
  std::unique_lock lock(progress_mutex);
  auto report_at = started + std::chrono::seconds(1);
  while (finished < specs.size() && !stopped()) {
    progress_changed.wait_until(lock, report_at);
    if (std::chrono::steady_clock::now() >= report_at) {
      spdlog::info(
          "loading clips: {}/{} built on {} thread(s), {:.1f} s", finished, specs.size(), threads,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
      report_at += std::chrono::seconds(1);
    }
  }
  lock.unlock();
  pool.clear();  // joins
  return outcomes;
}

}  // namespace

ClipSet::ClipSet(std::vector<std::shared_ptr<const motion::Clip>> clips,
                 std::vector<SkippedFile> skipped)
    : clips_(std::move(clips)), skipped_(std::move(skipped)) {
  by_name_.reserve(clips_.size());
  for (std::size_t i = 0; i < clips_.size(); ++i) by_name_.emplace(clips_[i]->name, i);
}

std::shared_ptr<const motion::Clip> ClipSet::find(std::string_view name) const noexcept {
  const auto* clip = lookup(name);
  return clip ? *clip : nullptr;
}

const std::shared_ptr<const motion::Clip>* ClipSet::lookup(std::string_view name) const noexcept {
  const auto found = by_name_.find(name);
  return found == by_name_.end() ? nullptr : &clips_[found->second];
}

std::shared_ptr<const motion::Clip> make_demo_clip() {
  motion::ClipSource demo;  // no files: the embedded demo
  demo.name = std::string(kDemoClipName);
  demo.demo_strides = 4;
  demo.fps = 120.0;
  motion::Clip clip =
      motion::ClipBuilder(
          served_recipe(std::move(demo), 0.01,
                        motion::LoopChoice{.kind = motion::LoopChoice::Kind::automatic}))
          .build();
  log_built_clip(clip, spdlog::level::info);
  return std::make_shared<const motion::Clip>(std::move(clip));
}

std::shared_ptr<const ClipSet> build_clip_set(const std::vector<ClipSpec>& specs, unsigned threads,
                                              const std::atomic<bool>* cancelled) {
  const auto started = std::chrono::steady_clock::now();
  // Names first: they are cheap to check and end up in every LIST_CLIPS and STATS answer.
  for (const ClipSpec& spec : specs)
    if (const auto problem = clip_name_problem(spec.name))
      throw std::runtime_error(fmt::format("clip \"{}\" (declared at {}): name {}",
                                           printable_text(spec.name.substr(0, 64)), spec.origin,
                                           *problem));
  static const std::atomic<bool> never{false};
  std::vector<BuildOutcome> outcomes =
      build_in_parallel(specs, threads, cancelled != nullptr ? *cancelled : never);
  if (cancelled != nullptr && cancelled->load(std::memory_order_relaxed))
    throw std::runtime_error("the load was cancelled: mocapd is shutting down");
  std::vector<std::shared_ptr<const motion::Clip>> clips;
  std::vector<SkippedFile> skipped;
  if (specs.empty()) clips.push_back(make_demo_clip());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    BuildOutcome& outcome = outcomes[i];
    if (outcome.clip) {
      clips.push_back(std::move(outcome.clip));
    } else if (specs[i].skip_on_error && !outcome.error.empty()) {
      spdlog::warn("library: skipped {}: {}", specs[i].motion.string(), outcome.error);
      skipped.push_back({specs[i].motion, std::move(outcome.error)});
    } else if (!outcome.error.empty()) {
      throw std::runtime_error(fmt::format("clip \"{}\" (declared at {}): {}", specs[i].name,
                                           specs[i].origin, outcome.error));
    }
  }
  if (clips.empty())
    throw std::runtime_error(fmt::format(
        "none of the {} library clip(s) could be built (each skipped above)", specs.size()));
  auto set = std::make_shared<const ClipSet>(std::move(clips), std::move(skipped));
  check_set_servable(*set);
  spdlog::info("loaded {} clip(s) (parse, fit, loop) in {:.3f} s{}", set->clips().size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(),
               set->skipped().empty()
                   ? std::string()
                   : fmt::format(", {} library file(s) skipped", set->skipped().size()));
  return set;
}

}  // namespace mocap::daemon
