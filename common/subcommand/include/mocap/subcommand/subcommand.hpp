#pragma once
// What `mocap` and `mocapctl` share about subcommands: each registers itself on the top-level
// CLI11 app and hands back what to run once the command line has parsed; bad input from the
// user is a UsageError, which the program prints and exits with kExitBadInput.

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace mocap::subcommand {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;

// Bad input from the user (arguments, file contents, a request the server refused).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Command {
  CLI::App* app = nullptr;   // the subcommand, owned by the parent app
  std::function<int()> run;  // returns the exit status; throws UsageError on bad input
};

// Runs `action`; a std::invalid_argument from it (a library refusing what the user asked for)
// becomes a UsageError, its message after "CONTEXT: " when `context` is not empty.
template <typename Action>
auto invalid_argument_as_usage(const std::string& context, Action&& action) {
  try {
    return action();
  } catch (const std::invalid_argument& e) {
    throw UsageError(context.empty() ? e.what() : context + ": " + e.what());
  }
}

// Creates or truncates `path` and lets `body` write it; UsageError naming the path when the file
// cannot be created or written.
inline void write_file(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& body) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw UsageError("cannot create " + path.string() + ": " + std::strerror(errno));
  body(file);
  file.close();
  if (!file) throw UsageError("cannot write " + path.string() + ": " + std::strerror(errno));
}

}  // namespace mocap::subcommand
