#pragma once
// One SUBSCRIBE stream: its schedule (absolute deadlines on its rate's grid, so the rate never
// drifts), its clip clock and its bounded queue of undelivered frames (oldest dropped first).
// No I/O and no locking: the stream thread (stream_engine.hpp) drives it while it is
// registered, the session before and after.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocap/protocol/messages.hpp"
#include "pose_service.hpp"

namespace mocap::daemon {

using SteadyClock = std::chrono::steady_clock;

inline constexpr double kMinRateHz = 1.0;
inline constexpr double kMaxRateHz = 2000.0;
inline constexpr std::size_t kSubscriptionQueueFrames = 4;

// The rate actually delivered for a requested one (clamped to kMinRateHz..kMaxRateHz).
double delivered_rate(double requested_hz) noexcept;

std::uint64_t monotonic_ns(SteadyClock::time_point t) noexcept;

class Subscription {
 public:
  Subscription(std::uint32_t id, std::uint32_t request_id, const protocol::Subscribe& request,
               std::shared_ptr<const motion::Clip> clip, protocol::PoseLayout layout,
               SteadyClock::time_point start);

  std::uint32_t id() const noexcept { return id_; }
  std::uint32_t request_id() const noexcept { return request_id_; }
  double rate_hz() const noexcept { return rate_hz_; }
  bool finished() const noexcept { return finished_; }
  SteadyClock::time_point next_deadline() const noexcept;
  SteadyClock::duration period() const noexcept { return period_; }

  // Queues the frame due at `now` (its stamp and clip time). Slots missed since the last tick
  // (the server ran late) count as dropped, or with catch_up are queued first, each stamped
  // with its own slot's time; a frame pushed out of a full queue counts as dropped. After a
  // non-repeating stream passes the clip end it queues the final clamped pose and reports
  // finished().
  void produce(SteadyClock::time_point now) noexcept;

  bool has_queued() const noexcept { return queued_ != 0; }
  // Samples the oldest queued frame at its clip time and appends it as POSE with the drops
  // since the previous delivered one. Sampling waits until here because a pose is a function
  // of its clip time alone: frames dropped from the queue (a slow consumer) are never sampled.
  // A clip time or pose value that is not finite is never sent: the reason is logged, the
  // queue emptied, finished() set, and std::runtime_error thrown naming clip, time and bone.
  void take_frame(std::vector<std::byte>& out);

  // Clip seconds at `elapsed` wall seconds after the start (speed, wrap or clamp applied);
  // `past_end` is set when a non-repeating stream left the clip.
  double clip_time_at(double elapsed, bool& past_end) const noexcept;

  std::uint64_t frames_sent() const noexcept { return frames_sent_; }
  std::uint64_t frames_dropped() const noexcept { return frames_dropped_; }
  // Missed slots sent late (catch_up), included in frames_sent().
  std::uint64_t frames_caught_up() const noexcept { return frames_caught_up_; }

 private:
  struct QueuedFrame {
    std::uint64_t sequence = 0;
    std::uint64_t server_time_ns = 0;
    double clip_time = 0.0;  // wanted; clip_time_at keeps it inside what the sampler serves
    bool late = false;       // a missed slot queued by catch_up
  };

  SteadyClock::time_point slot_time(std::uint64_t slot) const noexcept;
  // Queues a frame for `at`; sets finished_ when a non-repeating stream is past its end.
  void queue_frame(SteadyClock::time_point at, bool late) noexcept;
  [[noreturn]] void fail(std::string reason);

  std::uint32_t id_;
  std::uint32_t request_id_;
  double rate_hz_;
  double start_time_;
  double speed_;
  bool repeat_;
  bool catch_up_;
  LayoutSampler sampler_;
  SteadyClock::time_point start_;  // the subscription, then the first frame: the clip clock
  SteadyClock::duration period_;
  // The first frame goes at once; slot n >= 1 is due at grid_origin_ + n * period_, where
  // grid_origin_ is the first frame's time rounded down to a multiple of the period on the
  // steady clock. Every stream of one rate so shares one grid, and a stream thread sends a
  // rate's frames in one burst, in the same order each tick (stream_engine.hpp).
  SteadyClock::time_point grid_origin_;
  std::uint64_t next_slot_ = 0;
  std::uint64_t next_sequence_ = 0;
  std::uint64_t next_delivered_sequence_ = 0;  // sequence the next frame has if none is dropped
  std::uint64_t frames_sent_ = 0;
  std::uint64_t frames_dropped_ = 0;
  std::uint64_t frames_caught_up_ = 0;
  bool finished_ = false;
  std::array<QueuedFrame, kSubscriptionQueueFrames> queue_{};  // ring, oldest at queue_head_
  std::size_t queue_head_ = 0;
  std::size_t queued_ = 0;
  std::vector<double> values_;  // one pose, reused
};

}  // namespace mocap::daemon
