#pragma once
// How many CPUs this test process may run on (the stream standby needs two).

#include <sched.h>

namespace mocap {

inline int allowed_cpu_count() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return ::sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 0;
}

}  // namespace mocap
