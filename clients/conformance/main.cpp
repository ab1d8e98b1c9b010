// mocap-conformance: checks a server against protocol/SPEC.md (docs/clients.md).
//   mocap-conformance [--case NAME...] [--list] [--timeout S] [--token T] [--allow-motion]
//                     [--role-token ROLE=T...] [--session-role ROLE] [--junit FILE]
//                     HOST:PORT|unix:PATH

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "junit_report.hpp"
#include "mocap/client/endpoint.hpp"
#include "mocap/version/version.hpp"
#include "roles.hpp"
#include "suite.hpp"

namespace {

using namespace mocap;
using namespace mocap::conformance;

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

constexpr std::string_view kUsage =
    R"(usage: mocap-conformance [--help] [--version] [--list] [--case NAME...] [--timeout S]
                         [--token T] [--allow-motion] [--junit FILE]
                         [--role-token ROLE=TOKEN...] [--session-role ROLE]
                         [--ca FILE] [--cert FILE] [--key FILE] [--server-name NAME]
                         HOST:PORT | [IPV6]:PORT | unix:PATH | tls://HOST:PORT

Runs the protocol conformance cases of protocol/SPEC.md against a running server and prints
one line per case (PASS name / FAIL name: reason / SKIP name: why), then "N passed, M failed".
Exit status: 0 when every case that ran passed, 1 when any failed, 2 for usage errors.
A case for an optional capability (rig-playback, ...) the server's WELCOME does not advertise
prints "SKIP name: the server does not offer capability X" and counts as neither.
The rig_playback cases change what the server's rig plays (never arming or starting it) and put
back the selection STATS reported; they skip while the rig is playing. The rig_deadman case
arms and plays the rig, so it runs only with --allow-motion.

  --list        print the case names with a summary and exit
  --case NAME   run only this case (repeatable; also --case A,B)
  --timeout S   seconds to wait for each answer (default 5)
  --token T     the server's auth token: checks that RELOAD with a wrong token is refused
                with unauthorized and the right one is accepted (skipped without it); the
                rig_playback cases need it when the server has one
  --allow-motion  let rig_deadman arm the server's rig, play it and disarm it again: only
                for a rig that may move (a simulated one, or a real one cleared to move)
  --role-token ROLE=TOKEN  a token of role observer, operator or rig (repeatable, one per
                role): roles_token_ROLE sends every request, RELOAD / RIG_CONTROL /
                RIG_PLAYBACK with that token, and checks each is served or refused
                unauthorized as SPEC 1.2's role table says (skipped without it)
  --session-role ROLE  the role the server gives this suite's sessions (none, observer,
                operator or rig: a --cert's role, else the server's anonymous role);
                roles_session checks every request without a token against it (default:
                observer once a --role-token is given, as mocapd's anonymous_role "auto";
                skipped with neither). With a rig (rig-control) the role cases arm, start
                and e-stop it, so they run only with --allow-motion
  --junit FILE  also write a JUnit XML report there: a testcase per case that ran, with its
                time and a failure or skipped element giving the reason
  --ca FILE     tls://: PEM CA file the server's certificate must chain to (default: the
                system's CAs)
  --cert FILE   tls://: PEM client certificate, for a server that asks for one
  --key FILE    tls://: PEM private key of --cert (default: in the --cert file)
  --server-name NAME  tls://: the name the server's certificate must carry (default: HOST)
  --version     print the version, protocol version and git description, and exit
)";

int usage_error(const std::string& message) {
  std::cerr << "mocap-conformance: " << message << "\n\n" << kUsage;
  return kExitUsage;
}

// --role-token ROLE=TOKEN into `tokens`: ROLE one that a credential can have, one token each.
void add_role_token(const std::string& text, std::map<Role, std::string>& tokens) {
  const std::size_t equals = text.find('=');
  const std::string name = text.substr(0, equals);
  if (equals == std::string::npos || equals + 1 == text.size())
    throw std::invalid_argument("--role-token: expected ROLE=TOKEN, got '" + text + "'");
  const std::optional<Role> role = role_named(name);
  if (!role || *role == Role::none)
    throw std::invalid_argument("--role-token " + text +
                                ": ROLE must be observer, operator or rig, got '" + name + "'");
  if (!tokens.emplace(*role, text.substr(equals + 1)).second)
    throw std::invalid_argument("--role-token: role " + name + " given twice");
}

// Runs the chosen cases (all when `wanted` is empty) in order, printing each one's line as it
// ends: PASS name, SKIP name: why, FAIL name: reason.
RunReport run_cases(const std::vector<Case>& cases, const std::set<std::string>& wanted,
                    Context& context, const std::string& server) {
  RunReport report{.server = server, .timestamp = utc_timestamp_now(), .seconds = 0.0, .cases = {}};
  const auto seconds_since = [](std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const auto run_start = std::chrono::steady_clock::now();
  for (const Case& c : cases) {
    if (!wanted.empty() && !wanted.contains(c.name)) continue;
    CaseResult result{.name = c.name, .outcome = Outcome::passed, .message = {}, .seconds = 0.0};
    const auto case_start = std::chrono::steady_clock::now();
    try {
      c.run(context);
      std::cout << "PASS " << c.name << std::endl;
    } catch (const CaseSkipped& skip) {
      result.outcome = Outcome::skipped;
      result.message = skip.what();
      std::cout << "SKIP " << c.name << ": " << skip.what() << std::endl;
    } catch (const std::exception& failure) {
      result.outcome = Outcome::failed;
      result.message = failure.what();
      std::cout << "FAIL " << c.name << ": " << failure.what() << std::endl;
    }
    result.seconds = seconds_since(case_start);
    report.cases.push_back(std::move(result));
  }
  report.seconds = seconds_since(run_start);
  return report;
}

// "N passed, M failed (K skipped)"; returns M.
std::size_t print_summary(const RunReport& report) {
  const auto count = [&](Outcome outcome) {
    return static_cast<std::size_t>(
        std::count_if(report.cases.begin(), report.cases.end(),
                      [&](const CaseResult& result) { return result.outcome == outcome; }));
  };
  const std::size_t failed = count(Outcome::failed);
  const std::size_t skipped = count(Outcome::skipped);
  std::cout << count(Outcome::passed) << " passed, " << failed << " failed";
  if (skipped > 0) std::cout << " (" << skipped << " skipped)";
  std::cout << std::endl;
  return failed;
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::set<std::string> wanted;
  bool list = false;
  Options options;
  std::optional<std::string> server;
  std::string junit_path;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(arg + " needs a value");
      return args[++i];
    };
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--version") {
      std::cout << version::version_text("mocap-conformance") << '\n';
      return 0;
    } else if (arg == "--junit") {
      junit_path = value();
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
    } else if (arg == "--role-token") {
      add_role_token(value(), options.role_tokens);
    } else if (arg == "--session-role") {
      const std::string name = value();
      options.session_role = role_named(name);
      if (!options.session_role)
        throw std::invalid_argument(
            "--session-role: expected none, observer, operator or rig, got '" + name + "'");
    } else if (arg == "--ca") {
      options.tls.ca_file = value();
    } else if (arg == "--cert") {
      options.tls.certificate_file = value();
    } else if (arg == "--key") {
      options.tls.private_key_file = value();
    } else if (arg == "--server-name") {
      options.tls.server_name = value();
    } else if (arg == "--allow-motion") {
      options.allow_motion = true;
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
  const net::TlsClientOptions& tls = options.tls;
  if (!options.endpoint.tls && (!tls.ca_file.empty() || !tls.certificate_file.empty() ||
                                !tls.private_key_file.empty() || !tls.server_name.empty()))
    throw std::invalid_argument("--ca, --cert, --key and --server-name need a tls:// server");
  // Opened before the run, so a report that cannot be written is a usage error, not a surprise
  // after minutes of cases.
  std::ofstream junit_file;
  if (!junit_path.empty()) {
    junit_file.open(junit_path, std::ios::binary | std::ios::trunc);
    if (!junit_file) throw std::invalid_argument("--junit: cannot write '" + junit_path + "'");
  }

  Context context(options);
  const RunReport report = run_cases(cases, wanted, context, *server);
  const std::size_t failed = print_summary(report);
  if (junit_file.is_open()) {
    junit_file << junit_xml(report);
    junit_file.close();
    if (!junit_file) {
      std::cerr << "mocap-conformance: --junit: writing '" << junit_path << "' failed\n";
      return kExitFailed;
    }
  }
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
