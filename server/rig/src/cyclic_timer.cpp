#include "mocap/rig/cyclic_timer.hpp"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace mocap::rig {

namespace {

std::int64_t read_clock(clockid_t clock) {
  timespec now{};
  clock_gettime(clock, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

// Touches the stack pages a tick may use, so none faults in later (they stay locked).
[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  volatile unsigned char* block = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) block[i] = 0;
}

}  // namespace

std::int64_t monotonic_ns() { return read_clock(CLOCK_MONOTONIC); }
std::int64_t thread_cpu_ns() { return read_clock(CLOCK_THREAD_CPUTIME_ID); }

void sleep_until_ns(std::int64_t deadline_ns) {
  const timespec when{static_cast<time_t>(deadline_ns / 1'000'000'000),
                      static_cast<long>(deadline_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &when, nullptr) == EINTR) {
  }
}

double percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const double rank =
      std::ceil(std::clamp(fraction, 0.0, 1.0) * static_cast<double>(values.size()));
  const std::size_t index =
      std::min(values.size() - 1, static_cast<std::size_t>(std::max(rank, 1.0)) - 1);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index),
                   values.end());
  return values[index];
}

std::string prepare_realtime_thread(int priority, std::size_t stack_bytes) {
  std::string refused;
  auto note = [&](const std::string& what) { refused += (refused.empty() ? "" : "; ") + what; };
  if (priority <= 0) return refused;
  {
    sched_param param{};
    param.sched_priority = priority;
    if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param))
      note("SCHED_FIFO priority " + std::to_string(priority) + " refused (" + std::strerror(error) +
           ")");
  }
  // MCL_FUTURE under a finite RLIMIT_MEMLOCK would make later allocations fail once the limit
  // is reached: lock future pages only when the limit is (or can be made) unlimited.
  rlimit limit{};
  getrlimit(RLIMIT_MEMLOCK, &limit);
  if (limit.rlim_cur != RLIM_INFINITY) {
    const rlimit unlimited{RLIM_INFINITY, RLIM_INFINITY};
    if (setrlimit(RLIMIT_MEMLOCK, &unlimited) == 0) limit = unlimited;
  }
  int flags = MCL_CURRENT;
  if (limit.rlim_cur == RLIM_INFINITY) flags |= MCL_FUTURE;
#ifdef MCL_ONFAULT
  // Lock pages as they are first touched: other threads' untouched stacks stay uncommitted.
  flags |= MCL_ONFAULT;
#endif
  if (mlockall(flags) != 0)
    note(std::string("mlockall refused (") + std::strerror(errno) + ")");
  else if (!(flags & MCL_FUTURE))
    note("RLIMIT_MEMLOCK is finite: only the memory mapped so far is locked");
  prefault_stack(stack_bytes);
  return refused;
}

CyclicTimer::CyclicTimer(std::int64_t period_ns, std::size_t history, std::mutex* statistics_lock)
    : period_ns_(period_ns),
      history_(std::max<std::size_t>(history, 1)),
      statistics_lock_(statistics_lock) {
  jitter_us_.reserve(history_);
  work_us_.reserve(history_);
}

void CyclicTimer::start() {
  wake_ = monotonic_ns();
  wake_cpu_ = thread_cpu_ns();
  next_ = wake_ + period_ns_;
  last_wake_ = 0;
}

void CyclicTimer::record(std::vector<double>& ring, std::size_t& next, double value) {
  if (ring.size() < history_)
    ring.push_back(value);  // within the reserved capacity: no allocation
  else
    ring[next] = value;
  next = (next + 1) % history_;
}

std::unique_lock<std::mutex> CyclicTimer::lock_statistics() const {
  return statistics_lock_ ? std::unique_lock<std::mutex>(*statistics_lock_)
                          : std::unique_lock<std::mutex>();
}

std::int64_t CyclicTimer::wait() {
  if (next_ == 0) start();
  const std::int64_t done = monotonic_ns();
  const std::int64_t work = done - wake_;
  const std::int64_t work_cpu = thread_cpu_ns() - wake_cpu_;
  const bool cpu_overrun = work_cpu > period_ns_;
  {
    const auto guard = lock_statistics();
    record(work_us_, work_next_, static_cast<double>(work) / 1e3);
    counts_.work_max_us = std::max(counts_.work_max_us, static_cast<double>(work) / 1e3);
    counts_.work_cpu_max_us =
        std::max(counts_.work_cpu_max_us, static_cast<double>(work_cpu) / 1e3);
    counts_.cpu_overruns += cpu_overrun ? 1 : 0;
    counts_.wall_overruns += work > period_ns_ ? 1 : 0;
    ++counts_.ticks;
  }

  sleep_until_ns(next_);
  const std::int64_t woke = monotonic_ns();
  const auto guard = lock_statistics();
  counts_.late_max_us = std::max(counts_.late_max_us, static_cast<double>(woke - next_) / 1e3);
  if (last_wake_ != 0) {
    const double jitter = std::abs(static_cast<double>(woke - last_wake_ - period_ns_)) / 1e3;
    record(jitter_us_, jitter_next_, jitter);
    counts_.jitter_max_us = std::max(counts_.jitter_max_us, jitter);
  }
  last_wake_ = woke;
  next_ += period_ns_;
  std::int64_t missed = 0;
  // Woke a whole period late: resynchronise rather than burst catch-up ticks.
  if (woke > next_) {
    missed = (woke - next_) / period_ns_ + 1;
    counts_.missed_periods += static_cast<std::uint64_t>(missed);
    if (cpu_overrun) counts_.missed_after_cpu_overrun += static_cast<std::uint64_t>(missed);
    next_ = woke + period_ns_;
    last_wake_ = 0;
  }
  wake_ = woke;
  wake_cpu_ = thread_cpu_ns();
  return missed;
}

CycleStatistics CyclicTimer::counters() const { return counts_; }

void CyclicTimer::copy_window(Window& into) const {
  into.jitter_us = jitter_us_;
  into.work_us = work_us_;
}

void CyclicTimer::copy_jitter_window(std::vector<double>& into) const { into = jitter_us_; }

CycleStatistics CyclicTimer::statistics() const {
  CycleStatistics s = counts_;
  s.jitter_p50_us = percentile(jitter_us_, 0.5);
  s.jitter_p99_us = percentile(jitter_us_, 0.99);
  s.work_p50_us = percentile(work_us_, 0.5);
  s.work_p99_us = percentile(work_us_, 0.99);
  return s;
}

}  // namespace mocap::rig
