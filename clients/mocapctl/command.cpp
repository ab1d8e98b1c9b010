#include "command.hpp"

#include <chrono>
#include <iostream>
#include <memory>
#include <utility>

#include "arguments.hpp"
#include "mocap/subcommand/tls_options.hpp"

namespace mocap::ctl {

client::Endpoint server_endpoint(const GlobalOptions& options, const std::string& address_flag) {
  client::Endpoint endpoint = client::parse_endpoint(options.server);
  if (options.tls) {
    if (endpoint.kind != client::Endpoint::Kind::tcp)
      throw UsageError("--tls: TLS runs over TCP only, not to " + options.server);
    endpoint.tls = true;
  }
  subcommand::refuse_tls_options_without_tls(
      options.tls_options, endpoint.tls, "add --tls or use " + address_flag + " tls://HOST:PORT");
  return endpoint;
}

client::Client connect(const GlobalOptions& options, const std::string& client_name) {
  client::ClientOptions client_options;
  client_options.client_name = client_name;
  client_options.timeout = std::chrono::milliseconds(options.timeout_ms);
  client_options.tls = options.tls_options;
  return client::Client(server_endpoint(options), client_options);
}

CLI::Option* add_clip_argument(CLI::App& app, std::string& clip) {
  return app.add_option("clip", clip, "Clip name (see `list`)")->required();
}

CLI::Option* add_mode_option(CLI::App& app, std::string& mode) {
  return app.add_option("--mode", mode, "raw, fit or loop")
      ->check(CLI::IsMember(kModeNames))
      ->capture_default_str();
}

CLI::Option* add_kind_option(CLI::App& app, std::string& kind) {
  return app
      .add_option("--kind", kind, "dof_values, local_quaternions, world_transforms or world_tips")
      ->check(CLI::IsMember(kKindNames))
      ->capture_default_str();
}

CLI::Option* add_bones_option(CLI::App& app, std::string& bones) {
  return app.add_option("--bones", bones, "Comma-separated bone names or indices (default all)");
}

Command add_text_or_json_command(CLI::App& parent, const GlobalOptions& global,
                                 const std::string& name, const std::string& description,
                                 const std::string& json_help, RenderAnswer render) {
  auto json = std::make_shared<bool>(false);
  CLI::App* app = parent.add_subcommand(name, description);
  app->add_flag("--json", *json, json_help);
  return {app, [&global, json, render = std::move(render)] {
            client::Client client = connect(global);
            std::cout << render(client, *json);
            return kExitOk;
          }};
}

}  // namespace mocap::ctl
