// mocapd: the pose server. Serves the clips of a TOML config (or the embedded demo) over the
// mocapd protocol (protocol/SPEC.md) on TCP and Unix sockets. Exit codes: 0 clean shutdown,
// 1 runtime failure (bind, clip load), 2 usage or configuration error.

#include <malloc.h>

#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <asio/io_context.hpp>

#include "config.hpp"
#include "mocap/version/version.hpp"
#include "server.hpp"
#include "service_log.hpp"

namespace {

struct CommandLine {
  std::vector<std::string> listen;
  std::vector<std::string> clips;
  std::string config_path;
  std::string log_level;
  std::optional<std::string> auth_token;
  std::string port_file;
  std::string rig_file;
};

mocap::daemon::ServerOptions build_options(const CommandLine& line) {
  using namespace mocap::daemon;
  ServerOptions options;
  if (!line.config_path.empty()) {
    options.config = load_config_file(line.config_path);
    options.clip_source.config_file = line.config_path;
  }
  ServerConfig& config = options.config;
  if (!line.listen.empty()) {
    for (const std::string& endpoint : line.listen) parse_endpoint(endpoint);
    config.listen = line.listen;
  }
  for (const std::string& flag : line.clips)
    options.clip_source.flag_clips.push_back(parse_clip_flag(flag));
  merge_clips(config.clips, options.clip_source.flag_clips);
  if (!line.log_level.empty()) config.log_level = line.log_level;
  if (line.auth_token) config.auth_token = *line.auth_token;
  if (!line.port_file.empty()) options.port_file = line.port_file;
  if (!line.rig_file.empty()) {
    if (!config.rig) config.rig.emplace();
    config.rig->file = line.rig_file;
  }
  return options;
}

// Sessions contain their own exceptions (session.hpp); whatever still escapes a handler is
// logged and the loop goes on serving everyone else. run() returns normally once the server
// has shut down and the loop has no work left.
void run_until_stopped(asio::io_context& io) {
  for (;;) {
    try {
      io.run();
      return;
    } catch (const std::exception& e) {
      spdlog::error("I/O loop: uncaught exception (serving continues): {}", e.what());
    } catch (...) {
      spdlog::error(
          "I/O loop: uncaught exception that is not a std::exception (serving continues)");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  // A fixed threshold: glibc otherwise raises it to the size of each freed large block, so
  // multi-megabyte POSES answers would come from the heap and stay resident after they are sent.
  ::mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  CLI::App app{
      "mocapd: serves motion capture poses over the mocapd protocol (protocol/SPEC.md).\n"
      "With no arguments it serves the embedded demo clip \"demo\" on 127.0.0.1:47800.\n"
      "SIGHUP reloads the clips and the TLS certificate; SIGINT/SIGTERM shut down cleanly; "
      "SIGUSR1 e-stops the rig."};
  app.set_version_flag("--version", mocap::version::version_text("mocapd"),
                       "Print the version, protocol version and git description, then exit");
  CommandLine line;
  app.add_option("--listen", line.listen,
                 "endpoint to listen on (repeatable): HOST:PORT, [V6]:PORT, unix:/path, or "
                 "tls://HOST:PORT (TLS, with [server.tls] in --config); port 0 picks a free port; "
                 "replaces [server] listen")
      ->type_name("ENDPOINT");
  app.add_option("--clip", line.clips,
                 "clip to serve (repeatable): NAME=SKEL.asf:MOTION.amc[@fps][>DST.asf] or "
                 "NAME=MOTION.bvh[>DST.asf] (>DST.asf retargets onto DST); replaces a config "
                 "clip of the same name")
      ->type_name("SPEC");
  app.add_option("--config", line.config_path, "TOML config (see config/mocapd.reference.toml)")
      ->type_name("FILE");
  app.add_option("--log-level", line.log_level,
                 "trace, debug, info, warn, error, critical or off (overrides [log] level)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.add_option("--auth-token", line.auth_token,
                 "shared secret RELOAD must carry (overrides [server] auth_token)");
  app.add_option("--port-file", line.port_file,
                 "after binding, write the bound endpoints (one per line) to this file")
      ->type_name("FILE");
  app.add_option("--rig", line.rig_file,
                 "rig file to drive (config/rigs/*.toml); replaces [rig] file, the other [rig] "
                 "keys keep their values or defaults")
      ->type_name("FILE");
  CLI11_PARSE(app, argc, argv);

  auto logger = mocap::daemon::make_daemon_logger("mocapd");  // journal-aware (service_log.hpp)
  spdlog::set_default_logger(logger);

  mocap::daemon::ServerOptions options;
  try {
    options = build_options(line);
  } catch (const std::exception& e) {
    spdlog::critical("configuration error: {}", e.what());
    return 2;
  }
  options.notify_service_manager = true;
  spdlog::set_level(spdlog::level::from_str(options.config.log_level));

  try {
    asio::io_context io(1);
    mocap::daemon::Server server(io, std::move(options));
    server.start();
    run_until_stopped(io);
    server.join_workers();
    spdlog::info("stopped");
  } catch (const mocap::daemon::ConfigError& e) {
    // Found once the clips are loaded (an [[osc]] block's clip, bones or target): still the
    // config's fault.
    spdlog::critical("configuration error: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
  return 0;
}
