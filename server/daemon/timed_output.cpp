#include "timed_output.hpp"

#include <pthread.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "config.hpp"

namespace mocap::daemon {

protocol::QueryMode output_mode(const std::string& name) {
  if (name == "fit") return protocol::QueryMode::fit;
  if (name == "loop") return protocol::QueryMode::loop;
  return protocol::QueryMode::raw;
}

std::shared_ptr<const motion::Clip> output_clip(const ClipSet& clips, const std::string& name,
                                                const std::string& origin) {
  std::shared_ptr<const motion::Clip> clip =
      name.empty() ? (clips.clips().empty() ? nullptr : clips.clips().front()) : clips.find(name);
  if (clip) return clip;
  std::string served;
  for (const auto& c : clips.clips()) served += (served.empty() ? "\"" : ", \"") + c->name + "\"";
  throw ConfigError(
      fmt::format("{}: no clip named \"{}\" (served: {})", origin, printable_text(name), served));
}

LayoutSampler output_sampler(std::shared_ptr<const motion::Clip> clip, protocol::QueryMode mode,
                             protocol::PoseKind kind, bool velocities,
                             const std::vector<std::uint16_t>& bones, const char* output,
                             const std::string& mode_origin, const std::string& bones_origin) {
  if (auto error = check_mode(*clip, mode, kind, output))
    throw ConfigError(fmt::format("{}: clip \"{}\" has no loop: {}", mode_origin, clip->name,
                                  clip->loop_unavailable));
  protocol::PoseLayout layout;
  if (auto error = make_layout(*clip, kind, velocities, bones, output, layout))
    throw ConfigError(fmt::format("{}: {}", bones_origin, error->text));
  return LayoutSampler(std::move(clip), std::move(layout), mode);
}

double output_clip_time(const ClipTiming& timing, const LayoutSampler& sampler,
                        std::uint64_t slot) {
  const double t = timing.start_time + timing.speed * (static_cast<double>(slot) / timing.rate_hz);
  if (sampler.mode() == protocol::QueryMode::loop) return t;
  const double duration = sampler.clip().raw.duration();
  if (!timing.repeat) return std::min(t, duration);
  return duration > 0.0 ? std::fmod(t, duration) : 0.0;
}

TimedOutputLoop::TimedOutputLoop(double rate_hz, std::atomic<std::uint64_t>& slots_skipped)
    : rate_hz_(rate_hz),
      period_s_(1.0 / rate_hz),
      max_catch_up_(std::max<std::uint64_t>(
          1, static_cast<std::uint64_t>(std::floor(kCatchUpWindow_s * rate_hz)))),
      slots_skipped_(slots_skipped) {}

TimedOutputLoop::~TimedOutputLoop() { stop(); }

void TimedOutputLoop::start(std::string thread_name, TickFunction tick) {
  tick_ = std::move(tick);
  thread_ = std::thread([this, name = std::move(thread_name)] { run(name); });
}

void TimedOutputLoop::stop() {
  {
    std::lock_guard lock(stop_mutex_);
    stopping_ = true;
  }
  stop_signal_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::chrono::system_clock::time_point TimedOutputLoop::wall_time(const Tick& tick) const {
  // Integer nanoseconds from slot 0, so that stamps do not drift with floating-point error.
  const auto offset = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(
      static_cast<long double>(tick.slot) * 1e9L / static_cast<long double>(rate_hz_))));
  return tick.start_wall + std::chrono::duration_cast<std::chrono::system_clock::duration>(offset);
}

TimedOutputLoop::Clock::time_point TimedOutputLoop::due(std::uint64_t slot) const {
  return start_ + std::chrono::duration_cast<Clock::duration>(
                      std::chrono::duration<double>(static_cast<double>(slot) * period_s_));
}

namespace {

// The steady and the wall clock read at one instant. Read one after the other, a preemption
// between the two reads (milliseconds on a loaded machine) would put every later wall-clock
// stamp that far ahead of the steady deadlines: OSC receivers then hold each bundle back until
// its timetag (liblo dispatches its messages later, outside the bundle), and ROS 2 sees stamps
// from the future. So the wall clock is read between two steady reads, and again while they
// lie far apart; the wall time is taken for the second steady read.
struct ClockPair {
  TimedOutputLoop::Clock::time_point steady;
  std::chrono::system_clock::time_point wall;
};

ClockPair read_clock_pair() {
  constexpr auto kClose = std::chrono::microseconds(20);
  ClockPair best{};
  auto best_gap = TimedOutputLoop::Clock::duration::max();
  for (int attempt = 0; attempt < 20; ++attempt) {
    const auto before = TimedOutputLoop::Clock::now();
    const auto wall = std::chrono::system_clock::now();
    const auto after = TimedOutputLoop::Clock::now();
    if (after - before < best_gap) {
      best_gap = after - before;
      // The wall reading happened somewhere in [before, after]: taking it for `after` can only
      // make stamps earlier than the truth (by at most the gap), never later.
      best = {after, wall};
    }
    if (best_gap <= kClose) break;
  }
  return best;
}

}  // namespace

void TimedOutputLoop::run(const std::string& thread_name) {
  pthread_setname_np(pthread_self(), thread_name.substr(0, 15).c_str());
  const ClockPair start = read_clock_pair();
  start_ = start.steady;
  start_wall_ = start.wall;
  std::uint64_t next_slot = 0;
  std::unique_lock lock(stop_mutex_);
  while (!stopping_) {
    if (stop_signal_.wait_until(lock, due(next_slot), [this] { return stopping_; })) break;
    lock.unlock();
    const Clock::time_point now = Clock::now();
    const double behind = std::chrono::duration<double>(now - start_).count() / period_s_;
    const auto current = std::max(next_slot, static_cast<std::uint64_t>(std::floor(behind)));
    if (current - next_slot >= max_catch_up_) {
      slots_skipped_ += current - next_slot - max_catch_up_ + 1;
      next_slot = current - max_catch_up_ + 1;
    }
    bool going = true;
    for (; next_slot <= current && going; ++next_slot)
      going = tick_(Tick{.slot = next_slot, .now = now, .start_wall = start_wall_});
    lock.lock();
    if (!going) break;
  }
}

}  // namespace mocap::daemon
