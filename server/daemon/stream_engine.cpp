#include "stream_engine.hpp"

#include <pthread.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstring>
#include <exception>

#include <spdlog/spdlog.h>

namespace mocap::daemon {

StreamEngine::StreamEngine(ServerStats& stats, int realtime_priority)
    : stats_(stats), realtime_priority_(realtime_priority) {}

StreamEngine::~StreamEngine() { stop(); }

void StreamEngine::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { run(); });
}

void StreamEngine::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  const std::lock_guard lock(mutex_);
  for (auto* heap : {&waiting_, &due_})
    for (const Slot& slot : *heap) slot.entry->registered_ = false;
  waiting_.clear();
  due_.clear();
}

bool StreamEngine::later_deadline(const Slot& a, const Slot& b) noexcept {
  return a.deadline > b.deadline;
}

bool StreamEngine::lower_priority(const Slot& a, const Slot& b) noexcept {
  if (a.period != b.period) return a.period > b.period;
  return a.deadline > b.deadline;
}

void StreamEngine::push_waiting(std::shared_ptr<StreamEntry> entry) {
  const Subscription& stream = *entry->stream;
  waiting_.push_back(Slot{stream.next_deadline().time_since_epoch().count(),
                          stream.period().count(), std::move(entry)});
  std::push_heap(waiting_.begin(), waiting_.end(), later_deadline);
}

void StreamEngine::add(const std::shared_ptr<StreamEntry>& entry) {
  {
    const std::lock_guard lock(mutex_);
    entry->registered_ = true;
    push_waiting(entry);
  }
  wake_.notify_all();
}

void StreamEngine::remove(StreamEntry& entry) {
  std::unique_lock lock(mutex_);
  // Left lazily in the heaps: the stream thread drops an unregistered entry when it pops it.
  entry.registered_ = false;
  idle_.wait(lock, [&] { return !entry.running_; });
}

void StreamEngine::run() {
  ::pthread_setname_np(::pthread_self(), "mocapd-stream");
  // The default 50 us timer slack would be half the 1 kHz jitter budget.
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (realtime_priority_ > 0) {
    sched_param param{};
    param.sched_priority = realtime_priority_;
    if (const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param))
      spdlog::warn("stream thread: SCHED_FIFO priority {} refused ({}); running it normally",
                   realtime_priority_, std::strerror(error));
    else
      spdlog::info("stream thread: SCHED_FIFO priority {}", realtime_priority_);
  }
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    const SteadyClock::rep now = SteadyClock::now().time_since_epoch().count();
    while (!waiting_.empty() && waiting_.front().deadline <= now) {
      std::pop_heap(waiting_.begin(), waiting_.end(), later_deadline);
      if (waiting_.back().entry->registered_) {
        due_.push_back(std::move(waiting_.back()));
        std::push_heap(due_.begin(), due_.end(), lower_priority);
      }
      waiting_.pop_back();
    }
    if (due_.empty()) {
      if (waiting_.empty())
        wake_.wait(lock);
      else
        wake_.wait_until(lock,
                         SteadyClock::time_point(SteadyClock::duration(waiting_.front().deadline)));
      continue;
    }
    std::pop_heap(due_.begin(), due_.end(), lower_priority);
    std::shared_ptr<StreamEntry> entry = std::move(due_.back().entry);
    due_.pop_back();
    if (!entry->registered_) continue;
    entry->running_ = true;
    lock.unlock();
    std::string error;
    const TickResult result = tick(*entry, error);
    lock.lock();
    entry->running_ = false;
    if (!entry->registered_) {  // removed while its frame was being sent
      idle_.notify_all();
      continue;
    }
    if (result == TickResult::again) {
      push_waiting(std::move(entry));
      continue;
    }
    entry->registered_ = false;
    lock.unlock();
    if (auto owner = entry->owner.lock()) {
      if (result == TickResult::connection_lost)
        owner->stream_connection_lost();
      else if (result != TickResult::output_closed)
        owner->stream_ended(entry->stream->id(), std::move(error));
    }
    entry.reset();  // may free the subscription and its clip: not under the lock
    lock.lock();
  }
}

StreamEngine::TickResult StreamEngine::tick(StreamEntry& entry, std::string& error) {
  Subscription& stream = *entry.stream;
  const std::uint64_t dropped_before = stream.frames_dropped();
  stream.produce(SteadyClock::now());
  stats_.frames_dropped += stream.frames_dropped() - dropped_before;
  bool handed_off = false;
  bool failed = false;
  {
    SessionOutput& output = *entry.output;
    const std::lock_guard lock(output.mutex);
    if (output.closed) return TickResult::output_closed;
    // While a write is pending the frame stays queued (drop-oldest) and leaves with a later one.
    if (!output.busy) {
      buffer_.clear();
      std::uint64_t frames = 0;
      try {
        while (stream.has_queued()) {
          const std::size_t before = buffer_.size();
          try {
            stream.take_frame(buffer_);
          } catch (...) {
            buffer_.resize(before);  // the frames before this one still go out
            throw;
          }
          ++frames;
        }
      } catch (const std::exception& e) {
        error = e.what();
        failed = true;
      }
      stats_.frames_sent += frames;
      std::size_t sent = 0;
      const SendStatus status = send_nonblocking(output.fd, buffer_, sent);
      if (status == SendStatus::failed) return TickResult::connection_lost;
      if (status == SendStatus::partial) {
        // The rest goes out through the session's Asio write, before anything else.
        output.handoff.assign(buffer_.begin() + static_cast<std::ptrdiff_t>(sent), buffer_.end());
        output.busy = true;
        handed_off = true;
      }
    }
  }
  if (handed_off)
    if (auto owner = entry.owner.lock()) owner->stream_output_waiting();
  if (buffer_.capacity() > 256u * 1024u) buffer_ = {};
  if (failed) return TickResult::failed;
  return stream.finished() ? TickResult::finished : TickResult::again;
}

}  // namespace mocap::daemon
