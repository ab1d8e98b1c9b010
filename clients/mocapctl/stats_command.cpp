// `mocapctl stats [--json]`: the server's counters (STATS).

#include <iostream>
#include <memory>
#include <string>
#include <variant>

#include "command.hpp"
#include "json_text.hpp"

namespace mocap::ctl {

namespace {

int run_stats(const GlobalOptions& global, bool json) {
  client::Client client = connect(global);
  const auto entries = client.stats();
  std::string out = json ? "{" : "";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& entry = entries[i];
    const auto* number = std::get_if<std::uint64_t>(&entry.value);
    if (json) {
      out += (i ? ", " : "") + json_quote(entry.key) + ": " +
             (number ? std::to_string(*number) : json_quote(std::get<std::string>(entry.value)));
    } else {
      out += entry.key + " " +
             (number ? std::to_string(*number) : std::get<std::string>(entry.value)) + '\n';
    }
  }
  if (json) out += "}\n";
  std::cout << out;
  return kExitOk;
}

}  // namespace

Command add_stats_command(CLI::App& parent, const GlobalOptions& global) {
  auto json = std::make_shared<bool>(false);
  CLI::App* app = parent.add_subcommand("stats", "Show server counters (STATS)");
  app->add_flag("--json", *json, "Print a JSON object");
  return {app, [&global, json] { return run_stats(global, *json); }};
}

}  // namespace mocap::ctl
