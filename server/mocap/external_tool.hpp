#pragma once
// Running an external program (gnuplot for `mocap plot`) without a shell, so paths need no
// quoting.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::cli {

// First executable `name` in the directories of $PATH, or nullopt.
std::optional<std::filesystem::path> find_on_path(std::string_view name);

// Runs `program args...` with `directory` as its working directory and waits. Returns its exit
// status, or a description of how it failed to start or died (e.g. "killed by signal 9").
struct ToolResult {
  bool ok = false;
  std::string failure;  // empty when ok
};
ToolResult run_tool(const std::filesystem::path& program, const std::vector<std::string>& args,
                    const std::filesystem::path& directory);

}  // namespace mocap::cli
