#include <string>

#include "mocap/version/version.hpp"

namespace mocap::version {

std::string version_text(std::string_view program) {
  // The first line is "NAME VERSION", the form help2man and packaging tools look for.
  return std::string(program) + " " + std::string(kVersion) + "\nprotocol version " +
         std::to_string(kProtocolVersion) + "\ngit " + std::string(git_description());
}

}  // namespace mocap::version
