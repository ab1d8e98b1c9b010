#include "stream_engine.hpp"

#include <pthread.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstring>
#include <exception>

#include <spdlog/spdlog.h>

namespace mocap::daemon {

StreamEngine::StreamEngine(ServerStats& stats, int realtime_priority, std::size_t threads,
                           int bulk_realtime_priority)
    : stats_(stats),
      realtime_priority_(realtime_priority),
      bulk_realtime_priority_(bulk_realtime_priority) {
  for (std::size_t i = 0; i < std::max<std::size_t>(threads, 1); ++i)
    threads_.push_back(std::make_unique<Thread>());
}

StreamEngine::~StreamEngine() { stop(); }

void StreamEngine::start() {
  for (std::size_t i = 0; i < threads_.size(); ++i) {
    Thread& thread = *threads_[i];
    if (thread.thread.joinable()) continue;
    thread.thread = std::thread([this, &thread, i] { run(thread, i); });
  }
}

void StreamEngine::stop() {
  for (auto& thread : threads_) {
    {
      const std::lock_guard lock(thread->mutex);
      thread->stopping = true;
    }
    thread->wake.notify_all();
  }
  for (auto& thread : threads_) {
    if (thread->thread.joinable()) thread->thread.join();
    const std::lock_guard lock(thread->mutex);
    for (auto* heap : {&thread->waiting, &thread->due})
      for (const Slot& slot : *heap) slot.entry->registered_ = false;
    thread->waiting.clear();
    thread->due.clear();
  }
}

bool StreamEngine::later_deadline(const Slot& a, const Slot& b) noexcept {
  return a.deadline > b.deadline;
}

bool StreamEngine::lower_priority(const Slot& a, const Slot& b) noexcept {
  if (a.period != b.period) return a.period > b.period;
  if (a.deadline != b.deadline) return a.deadline > b.deadline;
  return a.admission > b.admission;
}

void StreamEngine::push_waiting(Thread& thread, std::shared_ptr<StreamEntry> entry) {
  const Subscription& stream = *entry->stream;
  thread.waiting.push_back(Slot{stream.next_deadline().time_since_epoch().count(),
                                stream.period().count(), entry->admission_, std::move(entry)});
  std::push_heap(thread.waiting.begin(), thread.waiting.end(), later_deadline);
}

void StreamEngine::add(const std::shared_ptr<StreamEntry>& entry) {
  // With several threads the first serves only fast streams, so a 1 kHz stream is never behind
  // hundreds of slower ones sharing its thread; the others are dealt out in turn.
  std::size_t index = 0;
  if (threads_.size() > 1 && entry->stream->rate_hz() < kFastStreamHz)
    index = 1 + next_thread_.fetch_add(1, std::memory_order_relaxed) % (threads_.size() - 1);
  Thread& thread = *threads_[index];
  {
    const std::lock_guard lock(thread.mutex);
    entry->thread_index_ = index;
    entry->admission_ = next_admission_.fetch_add(1, std::memory_order_relaxed);
    entry->registered_ = true;
    push_waiting(thread, entry);
  }
  thread.wake.notify_all();
}

void StreamEngine::remove(StreamEntry& entry) {
  // thread_index_ was set under that thread's lock by add(), which happened before this call.
  Thread& thread = *threads_[entry.thread_index_];
  std::unique_lock lock(thread.mutex);
  // Left lazily in the heaps: the stream thread drops an unregistered entry when it pops it.
  entry.registered_ = false;
  thread.idle.wait(lock, [&] { return !entry.running_; });
}

void StreamEngine::run(Thread& thread, std::size_t index) {
  const std::string name =
      threads_.size() == 1 ? "mocapd-stream" : "mocapd-stream-" + std::to_string(index);
  ::pthread_setname_np(::pthread_self(), name.c_str());
  // The default 50 us timer slack would be half the 1 kHz jitter budget.
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  // The single thread or the fast lane has its own priority; the bulk threads have theirs (off
  // by default: a saturated real-time thread is throttled by the kernel).
  if (const int priority = index == 0 ? realtime_priority_ : bulk_realtime_priority_;
      priority > 0) {
    sched_param param{};
    param.sched_priority = priority;
    if (const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param))
      spdlog::warn("{}: SCHED_FIFO priority {} refused ({}); running it normally", name, priority,
                   std::strerror(error));
    else
      spdlog::info("{}: SCHED_FIFO priority {}", name, priority);
  }
  std::unique_lock lock(thread.mutex);
  while (!thread.stopping) {
    const SteadyClock::rep now = SteadyClock::now().time_since_epoch().count();
    while (!thread.waiting.empty() && thread.waiting.front().deadline <= now) {
      std::pop_heap(thread.waiting.begin(), thread.waiting.end(), later_deadline);
      if (thread.waiting.back().entry->registered_) {
        thread.due.push_back(std::move(thread.waiting.back()));
        std::push_heap(thread.due.begin(), thread.due.end(), lower_priority);
      }
      thread.waiting.pop_back();
    }
    if (thread.due.empty()) {
      if (thread.waiting.empty())
        thread.wake.wait(lock);
      else
        thread.wake.wait_until(
            lock, SteadyClock::time_point(SteadyClock::duration(thread.waiting.front().deadline)));
      continue;
    }
    std::pop_heap(thread.due.begin(), thread.due.end(), lower_priority);
    std::shared_ptr<StreamEntry> entry = std::move(thread.due.back().entry);
    thread.due.pop_back();
    if (!entry->registered_) continue;
    entry->running_ = true;
    lock.unlock();
    std::string error;
    const TickResult result = tick(thread, *entry, error);
    lock.lock();
    entry->running_ = false;
    if (!entry->registered_) {  // removed while its frame was being sent
      thread.idle.notify_all();
      continue;
    }
    if (result == TickResult::again) {
      push_waiting(thread, std::move(entry));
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

StreamEngine::TickResult StreamEngine::tick(Thread& thread, StreamEntry& entry,
                                            std::string& error) {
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
      thread.buffer.clear();
      std::uint64_t frames = 0;
      try {
        while (stream.has_queued()) {
          const std::size_t before = thread.buffer.size();
          try {
            stream.take_frame(thread.buffer);
          } catch (...) {
            thread.buffer.resize(before);  // the frames before this one still go out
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
      const SendStatus status = send_nonblocking(output.fd, thread.buffer, sent);
      if (status == SendStatus::failed) return TickResult::connection_lost;
      if (status == SendStatus::partial) {
        // The rest goes out through the session's Asio write, before anything else.
        output.handoff.assign(thread.buffer.begin() + static_cast<std::ptrdiff_t>(sent),
                              thread.buffer.end());
        output.busy = true;
        handed_off = true;
      }
    }
  }
  if (handed_off)
    if (auto owner = entry.owner.lock()) owner->stream_output_waiting();
  if (thread.buffer.capacity() > 256u * 1024u) thread.buffer = {};
  if (failed) return TickResult::failed;
  return stream.finished() ? TickResult::finished : TickResult::again;
}

}  // namespace mocap::daemon
