// mocap: the offline tool. Exit status: 0 success, 2 bad input (message on stderr), 1 internal.

#include <exception>
#include <iostream>
#include <stdexcept>
#include <vector>

#include <CLI/CLI.hpp>

#include "command.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/version/version.hpp"

namespace {

int run(int argc, char** argv) {
  using namespace mocap::cli;
  CLI::App app{"mocap: inspect, evaluate, export and play ASF/AMC and BVH motion capture"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every subcommand");
  app.set_version_flag("--version", mocap::version::version_text("mocap"),
                       "Print the version, protocol version and git description, then exit");

  const std::vector<Command> commands{
      add_inspect_command(app), add_fk_command(app),    add_sample_command(app),
      add_synth_command(app),   add_play_command(app),  add_fit_command(app),
      add_loop_command(app),    add_plot_command(app),  add_retarget_command(app),
      add_urdf_command(app),    add_export_command(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "mocap: " << e.what() << "\nRun with --help for usage.\n";
    return kExitBadInput;
  }

  for (const Command& command : commands)
    if (command.app->parsed()) return command.run();
  return kExitBadInput;  // unreachable: require_subcommand(1)
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mocap::cli;
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "mocap: error: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const mocap::motion::ParseError& e) {
    std::cerr << "mocap: error: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "mocap: internal error: " << e.what() << '\n';
    return kExitInternal;
  } catch (...) {
    std::cerr << "mocap: internal error: unknown exception\n";
    return kExitInternal;
  }
}
