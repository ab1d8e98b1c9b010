// `mocapctl rig arm|disarm|estop|play|stop|seek|select|status`: RIG_CONTROL, RIG_PLAYBACK
// (select) and the rig.* STATS keys.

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
  std::string clip, mode = "raw";
  double speed = 1.0;
  bool once = false;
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
  if (options.action == "select" && options.clip.empty())
    throw UsageError("rig select needs --clip NAME");
  client::Client client = connect(global);
  if (options.action == "status") return run_status(client, options.json);
  protocol::RigCommand command = protocol::RigCommand::select;
  protocol::RigStatus status;
  if (options.action == "select") {
    const protocol::QueryMode mode = options.mode == "fit"    ? protocol::QueryMode::fit
                                     : options.mode == "loop" ? protocol::QueryMode::loop
                                                              : protocol::QueryMode::raw;
    status = client.rig_playback({.token = options.token,
                                  .clip = options.clip,
                                  .mode = mode,
                                  .speed = options.speed,
                                  .loop = !options.once});
  } else {
    command = command_of(options.action);
    status =
        client.rig_control(command, options.token, options.action == "seek" ? options.time : 0.0);
  }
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
      "rig",
      "Control the servo rig (RIG_CONTROL), choose what it plays (select: RIG_PLAYBACK) or show "
      "its state (status: rig.* STATS keys)");
  app->add_option("action", options->action,
                  "arm, disarm, estop, play, stop, seek, select or status")
      ->required()
      ->check(
          CLI::IsMember({"arm", "disarm", "estop", "play", "stop", "seek", "select", "status"}));
  app->add_option("--token", options->token,
                  "the server's auth token (every command but estop needs it when set)");
  app->add_option("--time", options->time, "seek: clip seconds");
  app->add_option("--clip", options->clip, "select: the clip the rig plays");
  app->add_option("--mode", options->mode, "select: raw, fit or loop")
      ->check(CLI::IsMember({"raw", "fit", "loop"}));
  app->add_option("--speed", options->speed, "select: clip seconds per second, in (0, 100]");
  app->add_flag("--once", options->once, "select: play to the clip end once instead of looping");
  app->add_flag("--json", options->json, "Print JSON");
  return {app, [&global, options] { return run_rig(global, *options); }};
}

}  // namespace mocap::ctl
