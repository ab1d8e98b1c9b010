#include "output_file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>

#include "command.hpp"

namespace mocap::cli {

void write_file(const std::filesystem::path& path, const std::function<void(std::ostream&)>& body) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw UsageError("cannot create " + path.string() + ": " + std::strerror(errno));
  body(file);
  file.close();
  if (!file) throw UsageError("cannot write " + path.string() + ": " + std::strerror(errno));
}

}  // namespace mocap::cli
