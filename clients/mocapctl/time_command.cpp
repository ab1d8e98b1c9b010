// `mocapctl time [--samples N]`: clock offset and delay to the server (TIME, NTP formulas).

#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "command.hpp"

namespace mocap::ctl {

namespace {

std::string microseconds(std::int64_t ns) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(3) << static_cast<double>(ns) / 1e3 << " us";
  return text.str();
}

int run_time(const GlobalOptions& global, int samples) {
  client::Client client = connect(global);
  std::vector<client::TimeSample> collected;
  std::ostringstream out;
  for (int i = 0; i < samples; ++i) {
    collected.push_back(client.time_sample());
    out << "sample " << i + 1 << ": offset " << microseconds(collected.back().offset_ns())
        << "  delay " << microseconds(collected.back().delay_ns()) << '\n';
  }
  const client::ClockSync sync = client::clock_sync_from(collected);
  out << "offset " << microseconds(sync.offset_ns) << "  delay " << microseconds(sync.delay_ns)
      << "  (minimum-delay sample of " << sync.sample_count
      << "; offset = server clock - local steady clock)\n";
  std::cout << out.str();
  return kExitOk;
}

}  // namespace

Command add_time_command(CLI::App& parent, const GlobalOptions& global) {
  auto samples = std::make_shared<int>(8);
  CLI::App* app = parent.add_subcommand("time", "Measure clock offset and delay (TIME)");
  app->add_option("--samples", *samples, "TIME exchanges; the minimum-delay one is used")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  return {app, [&global, samples] { return run_time(global, *samples); }};
}

}  // namespace mocap::ctl
