#pragma once
// Shared plumbing of the mocapctl subcommands: global options, exit codes, usage errors.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/client/client.hpp"
#include "mocap/subcommand/subcommand.hpp"

namespace mocap::ctl {

using subcommand::Command;
using subcommand::kExitBadInput;  // bad arguments, or the server refused the request
using subcommand::kExitOk;
using subcommand::UsageError;              // bad command-line input found after parsing
inline constexpr int kExitConnection = 1;  // could not connect, or the connection broke

struct GlobalOptions {
  std::string server{client::kDefaultServer};
  int timeout_ms = 5000;
  bool tls = false;                   // --tls: TLS to a HOST:PORT --server (as tls://HOST:PORT)
  net::TlsClientOptions tls_options;  // --ca, --cert, --key, --server-name
};

// --server as an endpoint, TLS with --tls; UsageError for --tls on a unix socket, or --ca,
// --cert, --key or --server-name without TLS ("... or use ADDRESS_FLAG tls://HOST:PORT": the
// option the address came from, --redis for `bench --redis`).
client::Endpoint server_endpoint(const GlobalOptions& options,
                                 const std::string& address_flag = "--server");

// Connects to --server and performs the handshake.
client::Client connect(const GlobalOptions& options, const std::string& client_name = "mocapctl");

// The arguments several subcommands take, spelled and checked the same way in each.
CLI::Option* add_clip_argument(CLI::App& app, std::string& clip);  // required positional
CLI::Option* add_mode_option(CLI::App& app, std::string& mode);    // --mode raw|fit|loop
CLI::Option* add_kind_option(CLI::App& app, std::string& kind);    // --kind, the pose kinds
CLI::Option* add_bones_option(CLI::App& app, std::string& bones);  // --bones a,b,... (parse_bones)

// What a subcommand prints of the server's answer: JSON when `json`, else text.
using RenderAnswer = std::function<std::string(client::Client& client, bool json)>;
// A subcommand whose only option is --json: it connects, prints what `render` returns, exits 0.
Command add_text_or_json_command(CLI::App& parent, const GlobalOptions& global,
                                 const std::string& name, const std::string& description,
                                 const std::string& json_help, RenderAnswer render);

Command add_list_command(CLI::App& parent, const GlobalOptions& global);
Command add_skeleton_command(CLI::App& parent, const GlobalOptions& global);
Command add_query_command(CLI::App& parent, const GlobalOptions& global);
Command add_stream_command(CLI::App& parent, const GlobalOptions& global);
Command add_time_command(CLI::App& parent, const GlobalOptions& global);
Command add_stats_command(CLI::App& parent, const GlobalOptions& global);
Command add_bench_command(CLI::App& parent, const GlobalOptions& global);
Command add_rig_command(CLI::App& parent, const GlobalOptions& global);
Command add_export_command(CLI::App& parent, const GlobalOptions& global);

}  // namespace mocap::ctl
