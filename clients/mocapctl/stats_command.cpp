// `mocapctl stats [--json]`: the server's counters (STATS).

#include <string>
#include <variant>

#include "command.hpp"
#include "json_text.hpp"

namespace mocap::ctl {

namespace {

std::string render_stats(client::Client& client, bool json) {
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
  return out;
}

}  // namespace

Command add_stats_command(CLI::App& parent, const GlobalOptions& global) {
  return add_text_or_json_command(parent, global, "stats", "Show server counters (STATS)",
                                  "Print a JSON object", render_stats);
}

}  // namespace mocap::ctl
