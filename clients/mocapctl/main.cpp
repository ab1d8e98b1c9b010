// mocapctl: command-line client of mocapd (docs/clients.md).
//   mocapctl --server HOST:PORT list|skeleton|query|stream|time|stats|bench|rig|export ...

#include <iostream>
#include <stdexcept>
#include <vector>

#include <CLI/CLI.hpp>

#include "command.hpp"
#include "mocap/client/errors.hpp"
#include "mocap/subcommand/tls_options.hpp"
#include "mocap/version/version.hpp"

namespace mocap::ctl {

namespace {

int run(int argc, char** argv) {
  CLI::App app{"mocapctl: talk to a running mocapd pose server"};
  app.require_subcommand(1);
  app.set_version_flag("--version", version::version_text("mocapctl"),
                       "Print the version, protocol version and git description, then exit");
  GlobalOptions global;
  app.add_option("--server", global.server,
                 "Server address: HOST:PORT, [IPV6]:PORT, unix:/PATH, or tls://HOST:PORT")
      ->capture_default_str();
  app.add_flag("--tls", global.tls, "Speak TLS to a HOST:PORT --server (the same as tls://)");
  subcommand::add_tls_client_options(app, global.tls_options);
  app.add_option("--timeout-ms", global.timeout_ms, "Connect and per-request timeout")
      ->check(CLI::Range(1, 3'600'000))
      ->capture_default_str();

  const std::vector<Command> commands{
      add_list_command(app, global),   add_skeleton_command(app, global),
      add_query_command(app, global),  add_stream_command(app, global),
      add_time_command(app, global),   add_stats_command(app, global),
      add_bench_command(app, global),  add_rig_command(app, global),
      add_export_command(app, global),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForVersion& asked) {
    return app.exit(asked);
  } catch (const CLI::ParseError& error) {
    app.exit(error);
    return kExitBadInput;
  }

  try {
    for (const Command& command : commands)
      if (command.app->parsed()) return command.run();
    return kExitBadInput;
  } catch (const client::ConnectionError& error) {
    std::cerr << "mocapctl: " << error.what() << '\n';
    return kExitConnection;
  } catch (const std::exception& error) {
    // UsageError, ServerError, ProtocolError, CapabilityError, bad addresses, EncodeError.
    std::cerr << "mocapctl: " << error.what() << '\n';
    return kExitBadInput;
  }
}

}  // namespace
}  // namespace mocap::ctl

int main(int argc, char** argv) { return mocap::ctl::run(argc, argv); }
