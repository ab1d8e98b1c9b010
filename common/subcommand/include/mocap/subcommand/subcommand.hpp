#pragma once
// What `mocap` and `mocapctl` share about subcommands: each registers itself on the top-level
// CLI11 app and hands back what to run once the command line has parsed; bad input from the
// user is a UsageError, which the program prints and exits with kExitBadInput.

#include <functional>
#include <stdexcept>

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

}  // namespace mocap::subcommand
