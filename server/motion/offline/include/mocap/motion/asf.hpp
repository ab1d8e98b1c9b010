#pragma once
// Acclaim Skeleton File (ASF) reader and writer.

#include <cstddef>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

// Limits a caller may put on a skeleton beyond what the format requires, e.g. a server's wire
// limits. A skeleton over one is refused while it is read, at the bone or name that exceeds it.
struct AsfReadOptions {
  std::size_t max_bones = std::numeric_limits<std::size_t>::max();       // the root included
  std::size_t max_name_bytes = std::numeric_limits<std::size_t>::max();  // bone names, `:name`
  std::string limit_reason;  // why these limits, appended to their error messages
  // Bones from the root to the deepest bone (the root's children are at depth 1). Unlimited by
  // default; a server sets it because fitting and looping cost grows with every chain's depth.
  std::size_t max_depth = std::numeric_limits<std::size_t>::max();
};

// Parses ASF text. Throws ParseError naming file:line:column and what was expected. Beyond the
// syntax it refuses what no Skeleton could be built from: bone and skeleton names that are not
// valid UTF-8, negative lengths, limit pairs with min > max, and numbers beyond kMaxMagnitude
// (skeleton.hpp) in a direction, a length, the root position, a bone's offset (direction x
// length) or the distance of a rest-pose bone tip from the origin.
AsfSkeleton parse_asf(std::string_view text, std::string_view file_name = "<memory>",
                      const AsfReadOptions& options = {});
// Reads the file with read_whole_file (regular files only, never blocks on a FIFO).
AsfSkeleton read_asf_file(const std::filesystem::path& path, const AsfReadOptions& options = {});

// Writes ASF text that parse_asf reads back to identical data (shortest round-trip numbers).
std::string write_asf(const AsfSkeleton& skeleton);

// `skeleton` as ASF and AMC files name its bones: the root is always "root" there (AMC frames
// name it so), so a BVH root (bvh.hpp) is renamed. Throws std::invalid_argument when another
// bone already has that name.
AsfSkeleton asf_for_writing(const AsfSkeleton& skeleton);

}  // namespace mocap::motion
