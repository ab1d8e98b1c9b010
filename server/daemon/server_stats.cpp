#include "server_stats.hpp"

#include <unistd.h>

#include <fstream>

namespace mocap::daemon {

std::uint64_t resident_set_bytes() noexcept {
  // /proc/self/statm: size resident shared ... in pages.
  std::ifstream statm("/proc/self/statm");
  std::uint64_t size = 0;
  std::uint64_t resident = 0;
  if (!(statm >> size >> resident)) return 0;
  const long page = ::sysconf(_SC_PAGESIZE);
  return resident * static_cast<std::uint64_t>(page > 0 ? page : 4096);
}

}  // namespace mocap::daemon
