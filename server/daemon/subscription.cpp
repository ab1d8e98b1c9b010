#include "subscription.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "mocap/protocol/encode.hpp"

namespace mocap::daemon {

double delivered_rate(double requested_hz) noexcept {
  return std::clamp(requested_hz, kMinRateHz, kMaxRateHz);
}

std::uint64_t monotonic_ns(SteadyClock::time_point t) noexcept {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

Subscription::Subscription(std::uint32_t id, std::uint32_t request_id,
                           const protocol::Subscribe& request,
                           std::shared_ptr<const motion::Clip> clip, protocol::PoseLayout layout,
                           SteadyClock::time_point start)
    : id_(id),
      request_id_(request_id),
      rate_hz_(delivered_rate(request.rate_hz)),
      // Raw and fit without repeat clamp the start into the clip, as QUERY clamps its times
      // (SPEC 5.10); with repeat it wraps like every later time, and a loop takes any time.
      start_time_(request.mode == protocol::QueryMode::loop || request.repeat
                      ? request.start_time
                      : std::clamp(request.start_time, 0.0, clip->raw.duration())),
      speed_(request.speed),
      repeat_(request.repeat),
      catch_up_(request.catch_up),
      sampler_(std::move(clip), std::move(layout), request.mode),
      start_(start),
      period_(std::chrono::duration_cast<SteadyClock::duration>(
          std::chrono::duration<double>(1.0 / rate_hz_))) {}

SteadyClock::time_point Subscription::slot_time(std::uint64_t slot) const noexcept {
  if (slot == 0) return start_;
  return grid_origin_ + period_ * static_cast<std::int64_t>(slot);
}

SteadyClock::time_point Subscription::next_deadline() const noexcept {
  return slot_time(next_slot_);
}

double Subscription::clip_time_at(double elapsed, bool& past_end) const noexcept {
  const double duration = sampler_.clip().raw.duration();
  const double t = start_time_ + speed_ * elapsed;
  past_end = false;
  // A loop has no end in either direction: its clip time is never wrapped or clamped, and a
  // negative speed runs it backwards for ever (repeat is moot).
  if (sampler_.mode() == protocol::QueryMode::loop) return t;
  if (repeat_) {
    if (duration <= 0.0) return 0.0;
    const double wrapped = std::fmod(t, duration);
    return wrapped < 0.0 ? wrapped + duration : wrapped;
  }
  if (t > duration || t < 0.0) past_end = true;
  return std::clamp(t, 0.0, duration);
}

void Subscription::produce(SteadyClock::time_point now) noexcept {
  if (finished_) return;
  if (next_slot_ == 0) {
    start_ = now;  // the clip clock starts with the first frame
    grid_origin_ = period_.count() > 0
                       ? SteadyClock::time_point((now.time_since_epoch() / period_) * period_)
                       : now;
  }
  // The slot due now; slots between next_slot_ and it were missed because the server ran late.
  const auto since_origin = now - grid_origin_;
  std::uint64_t slot = next_slot_;
  if (since_origin >= period_ && period_.count() > 0) {
    const auto current = static_cast<std::uint64_t>(since_origin / period_);
    slot = std::max(slot, current);
  }
  std::uint64_t missed = slot - next_slot_;
  if (catch_up_) {
    // Only as many as the queue holds: older ones would be pushed out again at once.
    const std::uint64_t late = std::min<std::uint64_t>(missed, queue_.size() - 1);
    next_sequence_ += missed - late;
    frames_dropped_ += missed - late;
    for (std::uint64_t s = slot - late; s < slot && !finished_; ++s)
      queue_frame(slot_time(s), true);
    missed = 0;
  }
  next_sequence_ += missed;
  frames_dropped_ += missed;
  next_slot_ = slot + 1;
  if (!finished_) queue_frame(now, false);
}

void Subscription::queue_frame(SteadyClock::time_point at, bool late) noexcept {
  const double elapsed = std::chrono::duration<double>(at - start_).count();
  bool past_end = false;
  const QueuedFrame frame{.sequence = next_sequence_++,
                          .server_time_ns = monotonic_ns(at),
                          .clip_time = clip_time_at(elapsed, past_end),
                          .late = late};
  finished_ = past_end;
  if (queued_ == queue_.size()) {  // full: the oldest goes
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queued_;
    ++frames_dropped_;
  }
  queue_[(queue_head_ + queued_) % queue_.size()] = frame;
  ++queued_;
}

void Subscription::take_frame(std::vector<std::byte>& out) {
  if (queued_ == 0) return;
  const QueuedFrame& frame = queue_[queue_head_];
  values_.resize(sampler_.values_per_pose());
  if (!std::isfinite(frame.clip_time))
    fail(
        fmt::format("clip \"{}\" ({} mode): the clip time start_time + speed x elapsed "
                    "overflowed to {} after {} frames",
                    sampler_.clip().name, protocol::query_mode_name(sampler_.mode()),
                    frame.clip_time, frames_sent_));
  const double clip_time = sampler_.sample(frame.clip_time, values_);
  if (const std::size_t bad = first_non_finite(values_); bad != values_.size())
    fail(describe_non_finite_pose(sampler_, clip_time, bad, values_[bad]));
  // Sequence numbers count every produced frame, so the gap since the last delivered one is
  // exactly the number dropped in between (missed slots and frames pushed out of the queue).
  const std::uint64_t gap = frame.sequence - next_delivered_sequence_;
  const auto dropped = static_cast<std::uint32_t>(
      std::min<std::uint64_t>(gap, std::numeric_limits<std::uint32_t>::max()));
  const protocol::PoseStamp stamp{.subscription_id = id_,
                                  .sequence = frame.sequence,
                                  .server_time_ns = frame.server_time_ns,
                                  .clip_time = clip_time,
                                  .dropped_frames = dropped};
  protocol::encode_pose(request_id_, stamp, protocol::view_of(sampler_.layout()), values_, out,
                        protocol::ValueCheck::trusted);  // checked above
  next_delivered_sequence_ = frame.sequence + 1;
  ++frames_sent_;
  if (frame.late) ++frames_caught_up_;
  queue_head_ = (queue_head_ + 1) % queue_.size();
  --queued_;
}

void Subscription::fail(std::string reason) {
  // Nothing of the stream goes out after a pose it cannot send: the queue is dropped, and the
  // session ends the stream with UNSUBSCRIBED, then ERROR internal with this text.
  queued_ = 0;
  finished_ = true;
  spdlog::error("subscription {}: {}; stream stopped", id_, reason);
  throw std::runtime_error(std::move(reason));
}

}  // namespace mocap::daemon
