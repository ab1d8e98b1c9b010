#pragma once
// Writing the files `mocap` commands produce (CSV, gnuplot scripts), with errors naming the path.

#include <filesystem>
#include <functional>
#include <ostream>

namespace mocap::cli {

// Creates or truncates `path` and lets `body` write it; throws UsageError when the file cannot be
// created or written.
void write_file(const std::filesystem::path& path, const std::function<void(std::ostream&)>& body);

}  // namespace mocap::cli
