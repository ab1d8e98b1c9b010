#pragma once
// Reads a whole file into memory in one go (parsers then scan a string_view). The ASF and AMC
// readers use it, and so can anything else that loads a file it must not block on.

#include <filesystem>
#include <string>

namespace mocap::motion {

// The contents of the regular file at `path`. Anything else (a FIFO, a device, a socket, a
// directory) is refused before a byte is read, without blocking: the file is opened
// non-blocking and checked with fstat on the open descriptor, so neither a FIFO without a
// writer nor a file swapped in between check and open can stall the caller. Throws ParseError
// naming the file (line 0) when it is not a regular file or cannot be opened or read.
std::string read_whole_file(const std::filesystem::path& path);

}  // namespace mocap::motion
