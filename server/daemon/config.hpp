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

#include "rig_settings.hpp"

namespace mocap::daemon {

// A config problem, always naming where: "file:line:column: key: problem".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Which loop to build for a clip (key `loop`): the best window found automatically, an explicit
// frame window "A:B", or none.
struct LoopChoice {
  enum class Kind { automatic, window, off } kind = Kind::automatic;
  std::size_t start_frame = 0;  // window only
  std::size_t end_frame = 0;
};

// "auto", "off" or "A:B" (frames, A < B). Throws std::invalid_argument naming the problem.
LoopChoice parse_loop_choice(std::string_view text);

// One clip to serve. Relative paths in a config file are resolved against the file's folder.
struct ClipSpec {
  std::string name;
  std::filesystem::path skeleton;  // .asf
  std::filesystem::path motion;    // .amc
  double fps = 120.0;              // AMC files carry no rate; CMU/HDM05 use 120
  std::string origin;              // where it was declared, for error messages
  double fit_tolerance = 0.01;     // world-space fit bound, ASF length units
  LoopChoice loop{};
  // Key `retarget`: serve the motion retargeted onto this skeleton (motion/retarget.hpp):
  // same bones and dofs, other lengths; GET_SKELETON then returns it. Empty: as recorded.
  std::filesystem::path retarget{};
  std::string retarget_origin{};  // file:line:column of the key, for errors found at load
};

struct ServerConfig {
  std::vector<std::string> listen{"127.0.0.1:47800"};  // endpoint strings (see parse_endpoint)
  std::string auth_token;                              // empty: RELOAD needs no token
  std::uint32_t max_connections = 64;
  std::uint32_t max_frame_size = 16u * 1024u * 1024u;  // largest accepted payload, 1 KiB..16 MiB
  std::uint32_t worker_threads = 2;                    // QUERY evaluation pool
  std::uint32_t handshake_timeout_ms = 5000;           // HELLO must arrive within this
  std::uint32_t idle_timeout_ms = 300000;              // no request and no subscription
  std::uint32_t stream_threads = 1;                    // threads sending SUBSCRIBE streams
  std::uint32_t stream_realtime_priority = 0;  // SCHED_FIFO: single thread / fast lane; 0: normal
  std::uint32_t stream_bulk_realtime_priority = 0;  // SCHED_FIFO: the other stream threads
  std::uint32_t stream_standby_us = 0;  // > 0: standby for the first stream thread, this late
  std::uint32_t stream_spin_us = 0;     // > 0: the first stream thread polls this long per deadline
  std::string log_level = "info";
  std::vector<ClipSpec> clips;     // empty: serve the embedded demo clip
  std::optional<RigSettings> rig;  // [rig] or --rig: drive a servo rig from a playback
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

// A listen address: "HOST:PORT" (IPv4 or host name), "[V6]:PORT", or "unix:/path".
struct EndpointSpec {
  enum class Kind { tcp, unix_socket } kind = Kind::tcp;
  std::string host;  // tcp only
  std::uint16_t port = 0;
  std::string path;  // unix only
};
EndpointSpec parse_endpoint(std::string_view text);  // throws ConfigError

}  // namespace mocap::daemon
