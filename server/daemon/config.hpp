#pragma once
// mocapd configuration: the TOML file (config/mocapd.reference.toml documents every key) and
// the command-line overrides applied on top of it.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "access_settings.hpp"
#include "dds_settings.hpp"
#include "library_settings.hpp"
#include "mocap/motion/loop_choice.hpp"
#include "mocap/net/endpoint.hpp"
#include "osc_settings.hpp"
#include "rig_settings.hpp"

namespace mocap::daemon {

// A config problem, always naming where: "file:line:column: key: problem".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Key `loop`: "auto", "off" or "A:B" (frames, A < B). Throws std::invalid_argument naming the
// problem.
motion::LoopChoice parse_loop_choice(std::string_view text);

// Longest clip name, in bytes: every STATS key built from a name ("clip.NAME.duration_ms" is the
// longest) must fit the protocol's strings (SPEC.md 3: u16 byte length, at most 65535).
inline constexpr std::size_t kMaxClipNameBytes =
    0xFFFF - std::string_view("clip.").size() - std::string_view(".duration_ms").size();
static_assert(kMaxClipNameBytes == 65518);

// Why `name` cannot name a served clip (empty, not valid UTF-8, longer than kMaxClipNameBytes),
// or nullopt when it can.
std::optional<std::string> clip_name_problem(std::string_view name);

// `text` with control bytes and bytes that are not UTF-8 escaped as \xNN: input quoted into an
// error message keeps the message valid UTF-8.
std::string printable_text(std::string_view text);

// One clip to serve. Relative paths in a config file are resolved against the file's folder.
struct ClipSpec {
  std::string name;
  std::filesystem::path skeleton;  // .asf; empty for a BVH motion
  std::filesystem::path motion;    // .amc, or .bvh (skeleton, motion and rate in one)
  double fps = 120.0;              // AMC files carry no rate; CMU/HDM05 use 120. Not for BVH.
  std::string origin;              // where it was declared, for error messages
  double fit_tolerance = 0.01;     // world-space fit bound, ASF length units
  motion::LoopChoice loop{.kind = motion::LoopChoice::Kind::automatic};
  // Key `retarget`: serve the motion retargeted onto this skeleton (motion/retarget.hpp):
  // same bones and dofs, other lengths; GET_SKELETON then returns it. Empty: as recorded.
  std::filesystem::path retarget{};
  std::string retarget_origin{};  // file:line:column of the key, for errors found at load
  // Key `retarget_floor` (needs `retarget`): the retarget's floor constraint
  // (RetargetOptions::floor_constraint, `mocap retarget --floor`). Config file only.
  bool retarget_floor = false;
  // A [library] clip: a file that fails to load is reported and left out (the set is built
  // without it) instead of failing the start or reload.
  bool skip_on_error = false;
};

// [server.tls]: the certificate mocapd presents on its tls:// listeners, and how it checks the
// clients' (docs/server.md "Running on a network"). Each path's `*_origin` is the
// "FILE:LINE:COLUMN: server.tls.KEY" an error about that file names.
struct TlsSettings {
  std::filesystem::path certificate;  // PEM: the server's certificate, then its chain
  std::filesystem::path private_key;  // PEM: the certificate's key (unencrypted)
  std::filesystem::path client_ca;    // PEM: CAs whose client certificates are accepted; empty:
                                      //   none asked for
  bool require_client_cert = false;   // refuse clients without a certificate (needs client_ca)
  std::string min_version = "1.2";    // "1.2" or "1.3"
  std::string origin;                 // "FILE:LINE:COLUMN" of the [server.tls] table
  std::string certificate_origin;
  std::string private_key_origin;
  std::string client_ca_origin;
};

struct ServerConfig {
  std::vector<std::string> listen{"127.0.0.1:47800"};  // endpoint strings (see parse_endpoint)
  std::string auth_token;  // a credential named "auth_token" with role rig; empty: none
  AccessSettings access;   // [[server.credentials]], anonymous_role, auth_backoff_*
  // Start even when a TCP listener off loopback has neither TLS nor an auth token.
  bool allow_insecure_remote = false;
  std::optional<TlsSettings> tls;  // [server.tls]; needed by every tls:// listener
  std::uint32_t max_connections = 64;
  // Connections one peer may hold (TCP: remote address; Unix socket: the peer's uid). 0: the
  // default, connections_per_peer_limit().
  std::uint32_t max_connections_per_peer = 0;
  // Reply bytes (QUERY answers being evaluated, queued or being written) one session, and all
  // sessions together, may hold before reading pauses (docs/server.md "Memory bounds").
  std::uint32_t max_reply_bytes_per_session = 32u * 1024u * 1024u;
  std::uint32_t max_reply_bytes_total = 256u * 1024u * 1024u;
  std::uint32_t max_frame_size = 16u * 1024u * 1024u;  // largest accepted payload, 1 KiB..16 MiB
  std::uint32_t worker_threads = 2;                    // QUERY evaluation pool
  std::uint32_t handshake_timeout_ms = 5000;           // HELLO must arrive within this
  std::uint32_t idle_timeout_ms = 300000;              // no request and no subscription
  std::uint32_t load_threads = 0;    // threads building clips at start and reload; 0: one a core
  std::uint32_t stream_threads = 1;  // threads sending SUBSCRIBE streams
  std::uint32_t stream_realtime_priority = 0;  // SCHED_FIFO: single thread / fast lane; 0: normal
  std::uint32_t stream_bulk_realtime_priority = 0;  // SCHED_FIFO: the other stream threads
  std::uint32_t stream_standby_us = 0;  // > 0: standby for the first stream thread, this late
  std::uint32_t stream_spin_us = 0;     // > 0: the first stream thread polls this long per deadline
  std::string log_level = "info";
  std::vector<ClipSpec> clips;  // empty: serve the embedded demo clip; [library] ones too
  std::optional<LibrarySettings> library;    // [library]: a clip folder, scanned at every load
  std::vector<SkippedFile> library_skipped;  // the scan's reports (also logged as warnings)
  std::optional<RigSettings> rig;            // [rig] or --rig: drive a servo rig from a playback
  std::vector<OscSettings> osc;              // [[osc]]: OSC outputs (osc_publisher.hpp); start only
  std::vector<DdsSettings> dds;  // [[dds]]: ROS 2 publications (dds_publisher.hpp); start only
};

// Parses TOML text; `file_name` is used in error messages. Unknown keys and wrong types are
// errors (a typo must not silently fall back to a default).
ServerConfig parse_config(std::string_view text, const std::string& file_name,
                          const std::filesystem::path& base_dir = {});
ServerConfig load_config_file(const std::filesystem::path& path);

// "NAME=SKEL.asf:MOTION.amc[@fps]" as given to --clip.
ClipSpec parse_clip_flag(std::string_view flag);

// Adds or replaces (by name) clips from flags.
void merge_clips(std::vector<ClipSpec>& clips, const std::vector<ClipSpec>& overrides);

bool is_valid_log_level(std::string_view level) noexcept;

// The per-peer connection limit in effect: max_connections_per_peer, or when that is 0, seven
// eighths of max_connections (at least 1), so one peer can never take every slot.
std::uint32_t connections_per_peer_limit(const ServerConfig& config) noexcept;

// A listen address: "HOST:PORT" (IPv4 or host name), "[V6]:PORT", or "unix:/path"; port 0 picks a
// free port. The syntax is mocap::net's, shared with the clients' server addresses.
using EndpointSpec = net::Endpoint;
EndpointSpec parse_endpoint(std::string_view text);  // throws ConfigError ("\"TEXT\": problem")

}  // namespace mocap::daemon
