#pragma once
// What every timed pose output ([[osc]], [[dds]]) shares: the clip it plays and its sampler
// set-up, the clip-time rule (rate, speed, repeat, start_time), and a thread that ticks on
// absolute steady-clock deadlines at the output's rate, catching up on the slots a late thread
// missed (up to kCatchUpWindow_s of them, each with its own pose time) and counting the ones
// it drops. docs/server.md "OSC output" and "DDS output (ROS 2)".

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "clip_store.hpp"
#include "mocap/protocol/messages.hpp"
#include "pose_service.hpp"

namespace mocap::daemon {

// A late thread sends the slots it missed, up to this much of them.
inline constexpr double kCatchUpWindow_s = 0.1;

// How an output walks through its clip: slot n is for clip time start_time + speed * n / rate.
struct ClipTiming {
  double rate_hz = 60.0;
  double speed = 1.0;
  bool repeat = true;  // raw/fit: wrap at the clip end; false: hold the last pose
  double start_time = 0.0;
};

// "raw", "fit" or "loop" (the config parser allows no other).
protocol::QueryMode output_mode(const std::string& name);

// The clip an output plays: the one named, or when `name` is empty the first served. Throws
// ConfigError at `origin` naming the served clips when there is none of that name.
std::shared_ptr<const motion::Clip> output_clip(const ClipSet& clips, const std::string& name,
                                                const std::string& origin);

// A sampler of `clip` in `mode` for `bones` (every bone when empty), checked like a QUERY;
// throws ConfigError at `mode_origin` (no loop) or `bones_origin` (layout problems).
LayoutSampler output_sampler(std::shared_ptr<const motion::Clip> clip, protocol::QueryMode mode,
                             protocol::PoseKind kind, bool velocities,
                             const std::vector<std::uint16_t>& bones, const char* output,
                             const std::string& mode_origin, const std::string& bones_origin);

// The clip time of slot n: loop mode runs on without end; raw and fit wrap at the clip's end,
// or with repeat = false hold its last pose.
double output_clip_time(const ClipTiming& timing, const LayoutSampler& sampler, std::uint64_t slot);

// One thread ticking at a fixed rate on absolute deadlines from its start. Slot n is due at
// start + n / rate on the steady clock and is for the wall-clock time start_wall + n / rate
// (taken together with it). A thread that wakes late runs every slot it missed, oldest first,
// up to kCatchUpWindow_s of them; older ones are skipped and counted.
class TimedOutputLoop {
 public:
  using Clock = std::chrono::steady_clock;
  struct Tick {
    std::uint64_t slot = 0;
    Clock::time_point now;                             // when the thread woke for it
    std::chrono::system_clock::time_point start_wall;  // the wall-clock time of slot 0
  };
  // Runs one slot; false stops the loop (the output gives up, having logged why).
  using TickFunction = std::function<bool(const Tick&)>;

  TimedOutputLoop(double rate_hz, std::atomic<std::uint64_t>& slots_skipped);
  ~TimedOutputLoop();
  TimedOutputLoop(const TimedOutputLoop&) = delete;
  TimedOutputLoop& operator=(const TimedOutputLoop&) = delete;

  // Starts the thread (named `thread_name`, cut to 15 bytes); slot 0 runs at once.
  void start(std::string thread_name, TickFunction tick);
  void stop();  // stops and joins; idempotent

  double period_s() const noexcept { return period_s_; }
  // The wall-clock time slot `slot` is for.
  std::chrono::system_clock::time_point wall_time(const Tick& tick) const;

 private:
  void run(const std::string& thread_name);
  Clock::time_point due(std::uint64_t slot) const;

  double rate_hz_;
  double period_s_;
  std::uint64_t max_catch_up_;
  std::atomic<std::uint64_t>& slots_skipped_;
  TickFunction tick_;
  Clock::time_point start_;
  std::chrono::system_clock::time_point start_wall_;

  std::thread thread_;
  std::mutex stop_mutex_;
  std::condition_variable stop_signal_;
  bool stopping_ = false;
};

}  // namespace mocap::daemon
