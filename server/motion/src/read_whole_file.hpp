#pragma once
// Reads a whole file into memory in one go (parsers then scan a string_view).

#include <filesystem>
#include <string>

namespace mocap::motion::detail {

// Throws ParseError naming the file when it cannot be opened or read.
std::string read_whole_file(const std::filesystem::path& path);

}  // namespace mocap::motion::detail
