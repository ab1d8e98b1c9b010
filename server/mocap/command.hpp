#pragma once
// How subcommands plug into `mocap`: each registers itself on the top-level CLI11 app and
// hands back what to run once the command line has parsed.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/subcommand/subcommand.hpp"

namespace mocap::cli {

using subcommand::Command;
using subcommand::kExitBadInput;
using subcommand::kExitOk;
using subcommand::UsageError;  // bad arguments or file contents
inline constexpr int kExitInternal = 1;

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
Command add_export_command(CLI::App& parent);
Command add_urdf_command(CLI::App& parent);

}  // namespace mocap::cli
