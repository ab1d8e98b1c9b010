#pragma once
// Command-line pieces the pose-server load tools share: the options they all take, spelled,
// checked and described the same way, and the one stderr line of a failed run.

#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

namespace mocap::bench {

// mocapd's default listen address (config/mocapd.reference.toml).
inline constexpr const char* kDefaultServer = "127.0.0.1:47800";

// The poses a tool asks for, as named on the command line (mode_from_name, kind_from_name).
struct PoseChoice {
  std::string clip = "demo";
  std::string mode;
  std::string kind = "world_transforms";
};

inline void add_server_option(CLI::App& app, std::string& server) {
  app.add_option("--server", server, "HOST:PORT or unix:/PATH")->capture_default_str();
}

// --seconds (the measured window) and --warmup (load before it, as `warmup_help` says).
inline void add_window_options(CLI::App& app, double& seconds, double& warmup,
                               const std::string& warmup_help) {
  app.add_option("--seconds", seconds, "Measured window")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--warmup", warmup, warmup_help)
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
}

// --clip, --mode (described by `mode_help`) and --kind of the poses asked for.
inline void add_pose_options(CLI::App& app, PoseChoice& poses, const std::string& mode_help) {
  app.add_option("--clip", poses.clip)->capture_default_str();
  app.add_option("--mode", poses.mode, mode_help)->capture_default_str();
  app.add_option("--kind", poses.kind,
                 "dof_values, local_quaternions, world_transforms, world_tips")
      ->capture_default_str();
}

// Runs `body`: its exit status, or 1 after "TOOL: what" on stderr when it throws.
template <typename Body>
int report_failure(const char* tool, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 1;
  }
}

}  // namespace mocap::bench
