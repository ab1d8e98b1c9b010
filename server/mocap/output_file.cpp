#include "output_file.hpp"

#include "command.hpp"

namespace mocap::cli {

void write_file(const std::filesystem::path& path, const std::function<void(std::ostream&)>& body) {
  subcommand::write_file(path, body);  // the one mocapctl uses too
}

}  // namespace mocap::cli
