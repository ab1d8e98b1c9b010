#pragma once
// The fixed-rate clock of a rig tick loop: absolute clock_nanosleep deadlines, resynchronising
// (never bursting catch-up ticks) after a missed period, and the statistics that tell a late
// wake-up caused by the host (the thread was not run) from one caused by the tick's own work.
// mocapd's rig thread, mocap-rig-drive and mocap-bench-rig-timing all tick on it.

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace mocap::rig {

// CLOCK_MONOTONIC and this thread's CPU time, in nanoseconds.
std::int64_t monotonic_ns();
std::int64_t thread_cpu_ns();
// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute; resumed after signals).
void sleep_until_ns(std::int64_t deadline_ns);

// The value at `fraction` (0..1] of the sorted values (nearest rank); 0 for none.
double percentile(std::vector<double> values, double fraction);

// For `priority` > 0: asks for SCHED_FIFO at `priority`, locks the process's memory (no page
// faults on later touches) and pre-faults `stack_bytes` of this thread's stack; 0 does nothing.
// Returns what was refused, empty when all was granted; nothing here is fatal.
std::string prepare_realtime_thread(int priority, std::size_t stack_bytes = 256 * 1024);

struct CycleStatistics {
  std::uint64_t ticks = 0;
  std::uint64_t missed_periods = 0;  // deadlines woken up from more than one period late
  // Ticks whose own work took longer than a period: by the thread's CPU time (ours) and by the
  // wall clock (ours or the thread being descheduled meanwhile).
  std::uint64_t cpu_overruns = 0;
  std::uint64_t wall_overruns = 0;
  // Missed periods that followed a tick whose work alone (CPU time) exceeded a period: the
  // misses the loop itself caused; the others are the host not running the thread.
  std::uint64_t missed_after_cpu_overrun = 0;
  double jitter_p50_us = 0, jitter_p99_us = 0, jitter_max_us = 0;  // |period - nominal|
  double late_max_us = 0;                                          // latest wake-up
  double work_p50_us = 0, work_p99_us = 0, work_max_us = 0;        // wall time of the work
  double work_cpu_max_us = 0;                                      // CPU time of the work
};

class CyclicTimer {
 public:
  // `history`: how many recent periods the percentiles cover (preallocated).
  // `statistics_lock`: when given, wait() holds it while it updates the counters and windows
  // (never while it sleeps), so another thread holding it may call counters(), copy_window()
  // and copy_jitter_window() while this one ticks. Without it the timer belongs to one thread.
  explicit CyclicTimer(std::int64_t period_ns, std::size_t history = 16384,
                       std::mutex* statistics_lock = nullptr);

  // The first deadline is one period from now.
  void start();
  // Ends this tick's work and sleeps until the next deadline. Returns the periods missed
  // (0 when on time); the next tick then integrates (missed + 1) periods. Never allocates.
  std::int64_t wait();

  std::int64_t period_ns() const { return period_ns_; }
  // Allocates (sorts copies): call it off the tick path, or from another thread under a lock.
  CycleStatistics statistics() const;
  // The raw windows, for a caller that copies them under its own lock and sorts outside it.
  struct Window {
    std::vector<double> jitter_us, work_us;
  };
  void copy_window(Window& into) const;
  // The period jitter window alone (half the copy, for a reader that reports only jitter).
  void copy_jitter_window(std::vector<double>& into) const;
  // Counters and maxima only: cheap, no allocation.
  CycleStatistics counters() const;

 private:
  void record(std::vector<double>& ring, std::size_t& next, double value);
  std::unique_lock<std::mutex> lock_statistics() const;

  std::int64_t period_ns_;
  std::size_t history_;
  std::mutex* statistics_lock_;
  std::int64_t next_ = 0;       // the deadline being slept towards
  std::int64_t wake_ = 0;       // when this tick's work began
  std::int64_t wake_cpu_ = 0;   // the thread's CPU time then
  std::int64_t last_wake_ = 0;  // 0: no period to measure (start, or after a miss)
  CycleStatistics counts_;
  std::vector<double> jitter_us_, work_us_;
  std::size_t jitter_next_ = 0, work_next_ = 0;
};

}  // namespace mocap::rig
