#pragma once
// Acclaim Motion Capture (AMC) reader and writer.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

enum class MissingBonePolicy {
  error,              // a frame that omits an animated bone is a ParseError
  zero_with_warning,  // missing values become 0 and a warning is recorded
};

struct AmcReadOptions {
  MissingBonePolicy missing_bones = MissingBonePolicy::error;
  std::vector<std::string>* warnings = nullptr;  // receives "file:line: ..." texts if set
};

// Parses AMC text against its skeleton. Throws ParseError naming file:line:column, also for a
// value beyond kMaxMagnitude (skeleton.hpp). One frame is a valid motion.
AmcMotion parse_amc(std::string_view text, const AsfSkeleton& skeleton,
                    const AmcReadOptions& options = {}, std::string_view file_name = "<memory>");
// Reads the file with read_whole_file (regular files only, never blocks on a FIFO).
AmcMotion read_amc_file(const std::filesystem::path& path, const AsfSkeleton& skeleton,
                        const AmcReadOptions& options = {});

// Writes AMC text that parse_amc reads back to identical data.
std::string write_amc(const AmcMotion& motion, const AsfSkeleton& skeleton);

}  // namespace mocap::motion
