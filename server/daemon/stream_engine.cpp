#include "stream_engine.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstring>
#include <exception>

#include <spdlog/spdlog.h>

namespace mocap::daemon {

StreamEngine::StreamEngine(ServerStats& stats, StreamEngineOptions options)
    : stats_(stats), options_(options) {
  for (std::size_t i = 0; i < std::max<std::size_t>(options_.threads, 1); ++i)
    threads_.push_back(std::make_unique<Thread>());
}

StreamEngine::~StreamEngine() { stop(); }

namespace {

// The CPUs this process may run on, in order.
std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (::sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  return cpus;
}

// One step of a busy wait: tells the CPU (and a hypervisor) that this thread only polls.
inline void relax_cpu() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

}  // namespace

void StreamEngine::start() {
  // The standby only helps on another CPU than the thread it backs up, so both are pinned.
  int first_cpu = -1;
  int standby_cpu = -1;
  if (options_.standby_delay.count() > 0 && !threads_[0]->thread.joinable()) {
    const std::vector<int> cpus = allowed_cpus();
    if (cpus.size() >= 2) {
      first_cpu = cpus[0];
      standby_cpu = cpus[1];
    } else {
      spdlog::warn("stream standby: needs two CPUs, this process may use {}; not started",
                   cpus.size());
    }
  }
  std::ptrdiff_t starting = standby_cpu >= 0 ? 1 : 0;
  for (const auto& thread : threads_)
    if (!thread->thread.joinable()) ++starting;
  // Shared with the threads: one may still be returning from count_down() when start() wakes.
  const auto configured = std::make_shared<std::latch>(starting);
  for (std::size_t i = 0; i < threads_.size(); ++i) {
    Thread& thread = *threads_[i];
    if (thread.thread.joinable()) continue;
    const int cpu = i == 0 ? first_cpu : -1;
    thread.thread =
        std::thread([this, &thread, i, cpu, configured] { run(thread, i, cpu, *configured); });
  }
  if (standby_cpu >= 0) {
    Thread& thread = *threads_[0];
    thread.standby = std::thread([this, &thread, standby_cpu, configured] {
      run(thread, kStandby, standby_cpu, *configured);
    });
  }
  // So the port file (written after this) means the threads run as configured.
  configured->wait();
}

void StreamEngine::stop() {
  for (auto& thread : threads_) {
    {
      const std::lock_guard lock(thread->mutex);
      thread->stopping = true;
    }
    thread->wake.notify_all();
    thread->standby_wake.notify_all();
  }
  for (auto& thread : threads_) {
    if (thread->thread.joinable()) thread->thread.join();
    if (thread->standby.joinable()) thread->standby.join();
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

void StreamEngine::push_waiting(Thread& thread, std::shared_ptr<StreamEntry> entry) const {
  const Subscription& stream = *entry->stream;
  const SteadyClock::rep deadline = stream.next_deadline().time_since_epoch().count();
  thread.waiting.push_back(
      Slot{deadline, stream.period().count(), entry->admission_, std::move(entry)});
  std::push_heap(thread.waiting.begin(), thread.waiting.end(), later_deadline);
  if (thread.wake_at > deadline) thread.wake.notify_one();
  if (thread.standby_wake_at > deadline + options_.standby_delay.count())
    thread.standby_wake.notify_one();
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
}

void StreamEngine::remove(StreamEntry& entry) {
  // thread_index_ was set under that thread's lock by add(), which happened before this call.
  Thread& thread = *threads_[entry.thread_index_];
  std::unique_lock lock(thread.mutex);
  // Left lazily in the heaps: the stream thread drops an unregistered entry when it pops it.
  entry.registered_ = false;
  thread.idle.wait(lock, [&] { return !entry.running_; });
}

void StreamEngine::set_scheduling(const std::string& name, int priority, int cpu) const {
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (const int error = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set))
      spdlog::warn("{}: cannot pin it to CPU {} ({})", name, cpu, std::strerror(error));
    else
      spdlog::info("{}: pinned to CPU {}", name, cpu);
  }
  if (priority > 0) {
    sched_param param{};
    param.sched_priority = priority;
    if (const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param))
      spdlog::warn("{}: SCHED_FIFO priority {} refused ({}); running it normally", name, priority,
                   std::strerror(error));
    else
      spdlog::info("{}: SCHED_FIFO priority {}", name, priority);
  }
}

void StreamEngine::run(Thread& thread, std::size_t index, int cpu, std::latch& configured) {
  const bool standby = index == kStandby;
  const std::string name = standby                ? std::string("mocapd-standby")
                           : threads_.size() == 1 ? std::string("mocapd-stream")
                                                  : "mocapd-stream-" + std::to_string(index);
  ::pthread_setname_np(::pthread_self(), name.c_str());
  // The default 50 us timer slack would be half the 1 kHz jitter budget.
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  // The single thread or the fast lane (and its standby) has its own priority; the bulk threads
  // have theirs (off by default: a saturated real-time thread is throttled by the kernel).
  set_scheduling(
      name, standby || index == 0 ? options_.realtime_priority : options_.bulk_realtime_priority,
      cpu);
  configured.count_down();
  // The standby takes a stream only once it is this overdue.
  const SteadyClock::rep delay = standby ? options_.standby_delay.count() : 0;
  std::vector<std::byte> buffer;  // the frames of one send
  std::condition_variable& wake = standby ? thread.standby_wake : thread.wake;
  SteadyClock::rep& wake_at = standby ? thread.standby_wake_at : thread.wake_at;
  std::unique_lock lock(thread.mutex);
  while (!thread.stopping) {
    const SteadyClock::rep now = SteadyClock::now().time_since_epoch().count();
    while (!thread.waiting.empty() && thread.waiting.front().deadline + delay <= now) {
      std::pop_heap(thread.waiting.begin(), thread.waiting.end(), later_deadline);
      if (thread.waiting.back().entry->registered_) {
        thread.due.push_back(std::move(thread.waiting.back()));
        std::push_heap(thread.due.begin(), thread.due.end(), lower_priority);
      }
      thread.waiting.pop_back();
    }
    if (thread.due.empty()) {
      if (!thread.waiting.empty()) {
        wake_at = thread.waiting.front().deadline + delay;
        const SteadyClock::rep spin = standby || index != 0 ? 0 : options_.spin.count();
        const std::cv_status woke =
            wake.wait_until(lock, SteadyClock::time_point(SteadyClock::duration(wake_at - spin)));
        if (spin > 0 && woke == std::cv_status::timeout) {
          // Unlocked, so sessions can still add streams; one due earlier than wake_at waits
          // at most `spin` (it is found on the next pass).
          const SteadyClock::rep until = wake_at;
          lock.unlock();
          while (SteadyClock::now().time_since_epoch().count() < until) relax_cpu();
          lock.lock();
        }
      } else {
        wake_at = kNever;
        wake.wait(lock);
      }
      wake_at = kAwake;
      continue;
    }
    std::pop_heap(thread.due.begin(), thread.due.end(), lower_priority);
    std::shared_ptr<StreamEntry> entry = std::move(thread.due.back().entry);
    thread.due.pop_back();
    if (!entry->registered_) continue;
    entry->running_ = true;
    lock.unlock();
    std::string error;
    std::uint64_t frames = 0;
    const TickResult result = tick(*entry, buffer, frames, error);
    stats_.frames_sent += frames;
    if (standby) stats_.frames_standby += frames;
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

StreamEngine::TickResult StreamEngine::tick(StreamEntry& entry, std::vector<std::byte>& buffer,
                                            std::uint64_t& frames, std::string& error) {
  Subscription& stream = *entry.stream;
  const std::uint64_t dropped_before = stream.frames_dropped();
  const std::uint64_t caught_up_before = stream.frames_caught_up();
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
      buffer.clear();
      try {
        while (stream.has_queued()) {
          const std::size_t before = buffer.size();
          try {
            stream.take_frame(buffer);
          } catch (...) {
            buffer.resize(before);  // the frames before this one still go out
            throw;
          }
          ++frames;
        }
      } catch (const std::exception& e) {
        error = e.what();
        failed = true;
      }
      std::size_t sent = 0;
      const SendStatus status = output.send_now(buffer, sent);
      if (status == SendStatus::failed) return TickResult::connection_lost;
      if (status == SendStatus::partial) {
        // The rest goes out through the session's Asio write, before anything else.
        output.handoff.assign(buffer.begin() + static_cast<std::ptrdiff_t>(sent), buffer.end());
        output.busy = true;
        handed_off = true;
      }
    }
  }
  stats_.frames_caught_up += stream.frames_caught_up() - caught_up_before;
  if (handed_off)
    if (auto owner = entry.owner.lock()) owner->stream_output_waiting();
  if (buffer.capacity() > 256u * 1024u) buffer = {};
  if (failed) return TickResult::failed;
  return stream.finished() ? TickResult::finished : TickResult::again;
}

}  // namespace mocap::daemon
