// mocap-bench-host-stalls: how often does this machine stop running a thread that wants to run?
// One thread per CPU, each pinned and (when permitted) SCHED_FIFO at --priority, does nothing
// but read CLOCK_MONOTONIC; a step between two readings longer than --threshold-us is a stretch
// in which that CPU ran nothing of ours. On an otherwise idle guest with priority 99 nothing in
// the guest can preempt it for long, so what remains is the host not running the vCPU. Figures
// for docs/PERFORMANCE.md: stalls of 1 ms or more per CPU per second, the longest, and how many
// of them overlapped a stall on another CPU (the cases a standby thread there cannot cover).
//
//   build/bin/mocap-bench-host-stalls --seconds 10
//
// Real-time busy threads are throttled by the kernel (sched_rt_runtime_us, 50 ms of every
// second by default); steps of --throttle-ms or longer are counted apart as throttling.

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

#include "net_common.hpp"

namespace {

struct Stall {
  std::int64_t start_ns;
  std::int64_t length_ns;
};

std::int64_t monotonic_now_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

struct CpuResult {
  int cpu = 0;
  std::vector<Stall> stalls;  // threshold <= length < throttle
  std::size_t throttled = 0;  // steps of the throttle length or more
  bool realtime = false;
};

void watch(CpuResult& result, int priority, std::int64_t end_ns, std::int64_t threshold_ns,
           std::int64_t throttle_ns) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(result.cpu, &set);
  ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
  if (priority > 0) {
    sched_param param{};
    param.sched_priority = priority;
    result.realtime = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param) == 0;
  }
  result.stalls.reserve(4096);
  std::int64_t previous = monotonic_now_ns();
  while (previous < end_ns) {
    const std::int64_t now = monotonic_now_ns();
    const std::int64_t step = now - previous;
    if (step >= throttle_ns)
      ++result.throttled;
    else if (step >= threshold_ns && result.stalls.size() < result.stalls.capacity())
      result.stalls.push_back({previous, step});
    previous = now;
  }
}

bool overlaps(const Stall& a, const Stall& b) {
  return a.start_ns < b.start_ns + b.length_ns && b.start_ns < a.start_ns + a.length_ns;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  double threshold_us = 200.0;
  double throttle_ms = 20.0;
  int priority = 99;
  CLI::App app{
      "mocap-bench-host-stalls: one busy clock-reading thread per CPU; reports the stretches "
      "in which a CPU ran none of it (on an idle guest: the host not running the vCPU)"};
  app.add_option("--seconds", seconds, "How long to watch")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--threshold-us", threshold_us, "Shortest step counted as a stall")
      ->check(CLI::Range(1.0, 1e6));
  app.add_option("--throttle-ms", throttle_ms,
                 "Steps this long or longer are real-time throttling, counted apart")
      ->check(CLI::Range(1.0, 1e4));
  app.add_option("--priority", priority, "SCHED_FIFO priority of the threads; 0: normal")
      ->check(CLI::Range(0, 99));
  CLI11_PARSE(app, argc, argv);

  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    std::fprintf(stderr, "mocap-bench-host-stalls: sched_getaffinity: %s\n", std::strerror(errno));
    return 1;
  }
  std::vector<CpuResult> results;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &allowed)) {
      results.emplace_back();
      results.back().cpu = cpu;
    }

  const auto threshold_ns = static_cast<std::int64_t>(threshold_us * 1e3);
  const auto throttle_ns = static_cast<std::int64_t>(throttle_ms * 1e6);
  const std::int64_t end_ns = monotonic_now_ns() + static_cast<std::int64_t>(seconds * 1e9);
  std::vector<std::thread> threads;
  for (CpuResult& result : results)
    threads.emplace_back(watch, std::ref(result), priority, end_ns, threshold_ns, throttle_ns);
  for (std::thread& thread : threads) thread.join();

  std::printf("%zu CPU(s), %.1f s, threads %s\n", results.size(), seconds,
              priority == 0              ? "normally scheduled"
              : results.empty()          ? "-"
              : results.front().realtime ? "SCHED_FIFO"
                                         : "normally scheduled (SCHED_FIFO refused)");
  std::size_t long_total = 0;
  std::size_t long_overlapping = 0;
  for (const CpuResult& result : results) {
    std::size_t long_stalls = 0;
    std::size_t overlapping = 0;
    std::int64_t longest = 0;
    for (const Stall& stall : result.stalls) {
      longest = std::max(longest, stall.length_ns);
      if (stall.length_ns < 1'000'000) continue;
      ++long_stalls;
      for (const CpuResult& other : results) {
        if (other.cpu == result.cpu) continue;
        if (std::any_of(other.stalls.begin(), other.stalls.end(),
                        [&](const Stall& s) { return overlaps(stall, s); })) {
          ++overlapping;
          break;
        }
      }
    }
    long_total += long_stalls;
    long_overlapping += overlapping;
    std::printf(
        "cpu %d: %zu stalls of %.0f us or more, %zu of 1 ms or more (%.2f/s), longest %.0f us; "
        "%zu of those overlap a stall on another CPU; %zu throttled\n",
        result.cpu, result.stalls.size(), threshold_us, long_stalls,
        static_cast<double>(long_stalls) / seconds, static_cast<double>(longest) / 1e3, overlapping,
        result.throttled);
    const std::string prefix = "cpu" + std::to_string(result.cpu);
    mocap::bench::print_figure((prefix + "_stalls_1ms_per_s").c_str(),
                               static_cast<double>(long_stalls) / seconds);
    mocap::bench::print_figure((prefix + "_longest_stall_us").c_str(),
                               static_cast<double>(longest) / 1e3);
  }
  mocap::bench::print_figure("stalls_1ms_per_s_per_cpu",
                             results.empty() ? 0.0
                                             : static_cast<double>(long_total) / seconds /
                                                   static_cast<double>(results.size()));
  mocap::bench::print_figure(
      "stalls_1ms_overlapping_fraction",
      long_total == 0 ? 0.0
                      : static_cast<double>(long_overlapping) / static_cast<double>(long_total));
  return 0;
}
