#pragma once
// Shared plumbing of the mocapctl subcommands: global options, exit codes, usage errors.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/client/client.hpp"

namespace mocap::ctl {

inline constexpr int kExitOk = 0;
inline constexpr int kExitConnection = 1;  // could not connect, or the connection broke
inline constexpr int kExitBadInput = 2;    // bad arguments, or the server refused the request

// Bad command-line input found after parsing (exit status 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct GlobalOptions {
  std::string server{client::kDefaultServer};
  int timeout_ms = 5000;
};

// Connects to --server and performs the handshake.
client::Client connect(const GlobalOptions& options, const std::string& client_name = "mocapctl");

// A registered subcommand and what runs when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_list_command(CLI::App& parent, const GlobalOptions& global);
Command add_skeleton_command(CLI::App& parent, const GlobalOptions& global);
Command add_query_command(CLI::App& parent, const GlobalOptions& global);
Command add_stream_command(CLI::App& parent, const GlobalOptions& global);
Command add_time_command(CLI::App& parent, const GlobalOptions& global);
Command add_stats_command(CLI::App& parent, const GlobalOptions& global);
Command add_bench_command(CLI::App& parent, const GlobalOptions& global);
Command add_rig_command(CLI::App& parent, const GlobalOptions& global);

}  // namespace mocap::ctl
