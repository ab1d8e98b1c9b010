#pragma once
// Acclaim Skeleton File (ASF) reader and writer.

#include <filesystem>
#include <string>
#include <string_view>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

// Parses ASF text. Throws ParseError naming file:line:column and what was expected.
AsfSkeleton parse_asf(std::string_view text, std::string_view file_name = "<memory>");
AsfSkeleton read_asf_file(const std::filesystem::path& path);

// Writes ASF text that parse_asf reads back to identical data (shortest round-trip numbers).
std::string write_asf(const AsfSkeleton& skeleton);

}  // namespace mocap::motion
