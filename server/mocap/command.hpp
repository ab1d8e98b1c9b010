#pragma once
// How subcommands plug into `mocap`: each registers itself on the top-level CLI11 app and
// hands back what to run once the command line has parsed.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace mocap::cli {

// Bad input from the user (arguments, file contents): `mocap` prints it and exits with 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;

struct Command {
  CLI::App* app = nullptr;   // the subcommand, owned by the parent app
  std::function<int()> run;  // returns the exit status; throws UsageError on bad input
};

// The options several subcommands share, registered with one wording everywhere.
// Positional "skeleton" and "motion" (both required).
void add_clip_files(CLI::App& app, std::string& asf_path, std::string& amc_path);
// --fps with its default shown: frame i of the AMC is at i / fps.
void add_fps_option(CLI::App& app, double& fps);
// --json with `what` as its help text.
void add_json_flag(CLI::App& app, bool& json,
                   const std::string& what = "Print JSON instead of text");
// -q,--quiet: no progress line on stderr.
void add_quiet_flag(CLI::App& app, bool& quiet);

Command add_inspect_command(CLI::App& parent);
Command add_fk_command(CLI::App& parent);
Command add_sample_command(CLI::App& parent);
Command add_synth_command(CLI::App& parent);
Command add_play_command(CLI::App& parent);
Command add_fit_command(CLI::App& parent);
Command add_loop_command(CLI::App& parent);
Command add_plot_command(CLI::App& parent);
Command add_retarget_command(CLI::App& parent);

}  // namespace mocap::cli
