// `mocapctl rig arm|disarm|estop|play|stop|seek|status`: RIG_CONTROL, and the rig.* STATS keys.

#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <variant>

#include "command.hpp"
#include "json_text.hpp"

namespace mocap::ctl {

namespace {

struct RigOptions {
  std::string action;
  std::string token;
  double time = NAN;
  bool json = false;
};

protocol::RigCommand command_of(const std::string& action) {
  if (action == "arm") return protocol::RigCommand::arm;
  if (action == "disarm") return protocol::RigCommand::disarm;
  if (action == "estop") return protocol::RigCommand::estop;
  if (action == "play") return protocol::RigCommand::start;
  if (action == "stop") return protocol::RigCommand::stop;
  return protocol::RigCommand::seek;
}

int run_status(client::Client& client, bool json) {
  std::string out = json ? "{" : "";
  bool first = true;
  for (const auto& entry : client.stats()) {
    if (!entry.key.starts_with("rig.")) continue;
    const auto* number = std::get_if<std::uint64_t>(&entry.value);
    const std::string value = number ? std::to_string(*number) : std::get<std::string>(entry.value);
    if (json)
      out +=
          (first ? "" : ", ") + json_quote(entry.key) + ": " + (number ? value : json_quote(value));
    else
      out += entry.key + " " + value + '\n';
    first = false;
  }
  if (first) throw UsageError("the server reports no rig (no rig.* STATS keys)");
  std::cout << out << (json ? "}\n" : "");
  return kExitOk;
}

int run_rig(const GlobalOptions& global, const RigOptions& options) {
  if (options.action == "seek" && !std::isfinite(options.time))
    throw UsageError("rig seek needs --time SECONDS");
  client::Client client = connect(global);
  if (options.action == "status") return run_status(client, options.json);
  const protocol::RigCommand command = command_of(options.action);
  const protocol::RigStatus status =
      client.rig_control(command, options.token, options.action == "seek" ? options.time : 0.0);
  const std::string_view state = protocol::rig_state_name(status.state);
  if (options.json)
    std::cout << "{\"command\": " << json_quote(std::string(protocol::rig_command_name(command)))
              << ", \"state\": " << json_quote(std::string(state)) << "}\n";
  else
    std::cout << "rig " << protocol::rig_command_name(command) << ": " << state << '\n';
  return kExitOk;
}

}  // namespace

Command add_rig_command(CLI::App& parent, const GlobalOptions& global) {
  auto options = std::make_shared<RigOptions>();
  CLI::App* app = parent.add_subcommand(
      "rig", "Control the servo rig (RIG_CONTROL) or show its state (status: rig.* STATS keys)");
  app->add_option("action", options->action, "arm, disarm, estop, play, stop, seek or status")
      ->required()
      ->check(CLI::IsMember({"arm", "disarm", "estop", "play", "stop", "seek", "status"}));
  app->add_option("--token", options->token,
                  "the server's auth token (every command but estop needs it when set)");
  app->add_option("--time", options->time, "seek: clip seconds");
  app->add_flag("--json", options->json, "Print JSON");
  return {app, [&global, options] { return run_rig(global, *options); }};
}

}  // namespace mocap::ctl
