// mocap-conformance: checks a server against protocol/SPEC.md (docs/clients.md).
//   mocap-conformance [--case NAME...] [--list] [--timeout S] [--token T] HOST:PORT|unix:PATH

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/client/endpoint.hpp"
#include "suite.hpp"

namespace {

using namespace mocap;
using namespace mocap::conformance;

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

constexpr std::string_view kUsage =
    R"(usage: mocap-conformance [--help] [--list] [--case NAME...] [--timeout S] [--token T]
                         HOST:PORT | [IPV6]:PORT | unix:PATH

Runs the protocol conformance cases of protocol/SPEC.md against a running server and prints
one line per case (PASS name / FAIL name: reason / SKIP name: why), then "N passed, M failed".
Exit status: 0 when every case that ran passed, 1 when any failed, 2 for usage errors.
A case for an optional capability (rig-playback, ...) the server's WELCOME does not advertise
prints "SKIP name: the server does not offer capability X" and counts as neither.
The rig_playback cases change what the server's rig plays (never arming or starting it) and put
back the selection STATS reported; they skip while the rig is playing.

  --list        print the case names with a summary and exit
  --case NAME   run only this case (repeatable; also --case A,B)
  --timeout S   seconds to wait for each answer (default 5)
  --token T     the server's auth token: checks that RELOAD with a wrong token is refused
                with unauthorized and the right one is accepted (skipped without it); the
                rig_playback cases need it when the server has one
)";

int usage_error(const std::string& message) {
  std::cerr << "mocap-conformance: " << message << "\n\n" << kUsage;
  return kExitUsage;
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::set<std::string> wanted;
  bool list = false;
  Options options;
  std::optional<std::string> server;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(arg + " needs a value");
      return args[++i];
    };
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--list") {
      list = true;
    } else if (arg == "--case") {
      std::string names = value();
      for (std::size_t start = 0; start <= names.size();) {
        const std::size_t comma = std::min(names.find(',', start), names.size());
        if (comma > start) wanted.insert(names.substr(start, comma - start));
        start = comma + 1;
      }
    } else if (arg == "--timeout") {
      const std::string text = value();
      char* end = nullptr;
      const double seconds = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(seconds) || seconds <= 0 ||
          seconds > 3600)
        throw std::invalid_argument("--timeout: expected seconds in (0, 3600], got '" + text + "'");
      options.timeout = Millis(static_cast<std::int64_t>(std::ceil(seconds * 1000.0)));
    } else if (arg == "--token") {
      options.token = value();
    } else if (arg.starts_with("-")) {
      throw std::invalid_argument("unknown option '" + arg + "'");
    } else if (server) {
      throw std::invalid_argument("more than one server address ('" + *server + "', '" + arg +
                                  "')");
    } else {
      server = arg;
    }
  }

  std::vector<Case> cases = all_cases();
  for (const std::string& name : wanted)
    if (std::none_of(cases.begin(), cases.end(), [&](const Case& c) { return c.name == name; }))
      throw std::invalid_argument("--case: no case named '" + name + "' (--list shows them all)");
  if (list) {
    for (const Case& c : cases) std::cout << c.name << "  " << c.summary << '\n';
    return 0;
  }
  if (!server) throw std::invalid_argument("missing the server address");
  options.endpoint = client::parse_endpoint(*server);

  Context context(options);
  int passed = 0;
  int failed = 0;
  int skipped = 0;
  for (const Case& c : cases) {
    if (!wanted.empty() && !wanted.contains(c.name)) continue;
    try {
      c.run(context);
      std::cout << "PASS " << c.name << std::endl;
      ++passed;
    } catch (const CaseSkipped& skip) {
      std::cout << "SKIP " << c.name << ": " << skip.what() << std::endl;
      ++skipped;
    } catch (const std::exception& failure) {
      std::cout << "FAIL " << c.name << ": " << failure.what() << std::endl;
      ++failed;
    }
  }
  std::cout << passed << " passed, " << failed << " failed";
  if (skipped > 0) std::cout << " (" << skipped << " skipped)";
  std::cout << std::endl;
  return failed == 0 ? 0 : kExitFailed;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& error) {
    return usage_error(error.what());
  } catch (const std::exception& error) {
    std::cerr << "mocap-conformance: " << error.what() << '\n';
    return kExitFailed;
  }
}
