#include "config.hpp"

#include <charconv>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "access_config.hpp"
#include "config_fields.hpp"
#include "config_library.hpp"
#include "dds_config.hpp"
#include "mocap/motion/bvh.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/read_whole_file.hpp"
#include "mocap/protocol/text.hpp"
#include "osc_config.hpp"

namespace mocap::daemon {
namespace {

using protocol::utf8_sequence_length;
using namespace config_fields;

// A --clip flag as quoted in errors and origins: printable, and cut after this many bytes.
constexpr std::size_t kShownFlagBytes = 1024;

std::filesystem::path resolve(const std::filesystem::path& base, const std::string& path) {
  std::filesystem::path p(path);
  return p.is_relative() && !base.empty() ? base / p : p;
}

void parse_tls_table(const std::string& file, const std::filesystem::path& base,
                     const toml::table& table, ServerConfig& out) {
  TlsSettings tls;
  tls.origin = where(file, table.source());
  for (auto&& [key, node] : table) {
    const std::string name = "server.tls." + std::string(key.str());
    const toml::node& value = node;  // a lambda may not capture a structured binding (clang)
    const auto path_at = [&](std::string& origin) {
      const std::string text = require_string(file, value, name);
      if (text.empty()) fail_at(file, value, name, "must name a PEM file");
      origin = where(file, value.source()) + ": " + name;
      return resolve(base, text);
    };
    if (key == "certificate") {
      tls.certificate = path_at(tls.certificate_origin);
    } else if (key == "private_key") {
      tls.private_key = path_at(tls.private_key_origin);
    } else if (key == "client_ca") {
      // Empty is the default: no client certificates asked for.
      if (require_string(file, node, name).empty()) continue;
      tls.client_ca = path_at(tls.client_ca_origin);
    } else if (key == "require_client_cert") {
      tls.require_client_cert = require_bool(file, node, name);
    } else if (key == "min_version") {
      tls.min_version = require_choice(file, node, name, {"1.2", "1.3"});
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
  const auto missing = [&](std::string_view key, std::string_view why) {
    throw ConfigError(fmt::format("{}: server.tls.{}: {}", tls.origin, key, why));
  };
  if (tls.certificate.empty())
    missing("certificate", "missing (a [server.tls] table needs certificate and private_key)");
  if (tls.private_key.empty())
    missing("private_key", "missing (a [server.tls] table needs certificate and private_key)");
  if (tls.require_client_cert && tls.client_ca.empty())
    missing("client_ca", "missing: require_client_cert = true needs the CA to check them with");
  out.tls = std::move(tls);
}

void parse_server_table(const std::string& file, const std::filesystem::path& base,
                        const toml::table& table, ServerConfig& out) {
  for (auto&& [key, node] : table) {
    const std::string name = "server." + std::string(key.str());
    if (key == "tls") {
      const toml::table* tls = node.as_table();
      if (!tls) fail_at(file, node, name, "expected a table, got " + type_name(node));
      parse_tls_table(file, base, *tls, out);
    } else if (key == "allow_insecure_remote") {
      out.allow_insecure_remote = require_bool(file, node, name);
    } else if (key == "listen") {
      const toml::array* list = node.as_array();
      if (!list) fail_at(file, node, name, "expected an array of strings, got " + type_name(node));
      if (list->empty()) fail_at(file, node, name, "must list at least one endpoint");
      out.listen.clear();
      for (std::size_t i = 0; i < list->size(); ++i) {
        const std::string item_name = fmt::format("{}[{}]", name, i);
        std::string text = require_string(file, *list->get(i), item_name);
        try {
          parse_endpoint(text);
        } catch (const ConfigError& e) {
          fail_at(file, *list->get(i), item_name, e.what());
        }
        out.listen.push_back(std::move(text));
      }
    } else if (key == "auth_token") {
      out.auth_token = require_string(file, node, name);
    } else if (is_access_key(key.str())) {
      parse_access_key(file, key.str(), node, out.access);
    } else if (key == "max_connections") {
      out.max_connections = require_uint(file, node, name, 1, 100000);
    } else if (key == "max_connections_per_peer") {
      out.max_connections_per_peer = require_uint(file, node, name, 0, 100000);
    } else if (key == "max_reply_bytes_per_session") {
      out.max_reply_bytes_per_session = require_uint(file, node, name, 1 << 20, 0xFFFFFFFF);
    } else if (key == "max_reply_bytes_total") {
      // At least two of the largest POSES frames, so one always fits beside another.
      out.max_reply_bytes_total = require_uint(file, node, name, 32 << 20, 0xFFFFFFFF);
    } else if (key == "max_frame_size") {
      out.max_frame_size = require_uint(file, node, name, 1024, 16 * 1024 * 1024);
    } else if (key == "worker_threads") {
      out.worker_threads = require_uint(file, node, name, 1, 256);
    } else if (key == "load_threads") {
      out.load_threads = require_uint(file, node, name, 0, 256);
    } else if (key == "handshake_timeout_ms") {
      out.handshake_timeout_ms = require_uint(file, node, name, 1, 3600000);
    } else if (key == "idle_timeout_ms") {
      out.idle_timeout_ms = require_uint(file, node, name, 1, 86400000);
    } else if (key == "stream_threads") {
      out.stream_threads = require_uint(file, node, name, 1, 64);
    } else if (key == "stream_realtime_priority") {
      out.stream_realtime_priority = require_uint(file, node, name, 0, 99);
    } else if (key == "stream_bulk_realtime_priority") {
      out.stream_bulk_realtime_priority = require_uint(file, node, name, 0, 99);
    } else if (key == "stream_standby_us") {
      out.stream_standby_us = require_uint(file, node, name, 0, 100000);
    } else if (key == "stream_spin_us") {
      out.stream_spin_us = require_uint(file, node, name, 0, 1000);
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
}

void parse_rig_table(const std::string& file, const std::filesystem::path& base,
                     const toml::table& table, ServerConfig& out) {
  RigSettings rig;
  for (auto&& [key, node] : table) {
    const std::string name = "rig." + std::string(key.str());
    if (key == "file") {
      rig.file = resolve(base, require_string(file, node, name));
    } else if (key == "interface") {
      rig.interface = require_string(file, node, name);
    } else if (key == "backend") {
      rig.backend = require_choice(file, node, name, {"auto", "sim"});
    } else if (key == "clip") {
      rig.clip = require_string(file, node, name);
    } else if (key == "mode") {
      rig.mode = require_choice(file, node, name, {"raw", "fit", "loop"});
    } else if (key == "speed") {
      rig.speed = require_number(file, node, name);
      if (rig.speed <= 0.0 || rig.speed > 100.0)
        fail_at(file, node, name, fmt::format("must be in (0, 100], got {}", rig.speed));
    } else if (key == "loop") {
      rig.loop = require_bool(file, node, name);
    } else if (key == "start_time") {
      rig.start_time = require_number(file, node, name);
      if (rig.start_time < 0.0)
        fail_at(file, node, name, fmt::format("must be >= 0, got {}", rig.start_time));
    } else if (key == "armed_on_start") {
      rig.armed_on_start = require_bool(file, node, name);
    } else if (key == "play_on_start") {
      rig.play_on_start = require_bool(file, node, name);
    } else if (key == "estop_signal") {
      rig.estop_signal = require_choice(file, node, name, {"SIGUSR1", "SIGUSR2", "none"});
    } else if (key == "realtime_priority") {
      rig.realtime_priority = static_cast<int>(require_uint(file, node, name, 0, 99));
    } else if (key == "command_log") {
      rig.command_log = resolve(base, require_string(file, node, name));
    } else if (key == "command_log_flush_ms") {
      rig.command_log_flush_ms = static_cast<int>(require_uint(file, node, name, 1, 10000));
    } else if (key == "on_client_lost") {
      rig.on_client_lost = require_choice(file, node, name, {"stop", "hold", "continue"});
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
  if (rig.file.empty())
    throw ConfigError(fmt::format("{}: rig.file: missing (the [rig] section needs a rig file)",
                                  where(file, table.source())));
  out.rig = std::move(rig);
}

void parse_log_table(const std::string& file, const toml::table& table, ServerConfig& out) {
  for (auto&& [key, node] : table) {
    const std::string name = "log." + std::string(key.str());
    if (key == "level") {
      out.log_level = require_string(file, node, name);
      if (!is_valid_log_level(out.log_level))
        fail_at(file, node, name,
                "must be one of trace, debug, info, warn, error, critical, off; got \"" +
                    out.log_level + "\"");
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
}

ClipSpec parse_clip_table(const std::string& file, const std::filesystem::path& base,
                          const toml::table& table, std::size_t index) {
  ClipSpec clip;
  const toml::node* fps_node = nullptr;    // a BVH motion refuses it: it has its own Frame Time
  const toml::node* floor_node = nullptr;  // needs `retarget`, in any order
  clip.origin = where(file, table.source());
  const std::string prefix = fmt::format("clip[{}].", index);
  for (auto&& [key, node] : table) {
    const std::string name = prefix + std::string(key.str());
    if (key == "name") {
      clip.name = require_string(file, node, name);
      if (const auto problem = clip_name_problem(clip.name)) fail_at(file, node, name, *problem);
    } else if (key == "skeleton") {
      clip.skeleton = resolve(base, require_string(file, node, name));
    } else if (key == "motion") {
      clip.motion = resolve(base, require_string(file, node, name));
    } else if (key == "fps") {
      fps_node = &node;
      clip.fps = require_clip_fps(file, node, name);
    } else if (key == "fit_tolerance") {
      clip.fit_tolerance = require_fit_tolerance(file, node, name);
    } else if (key == "loop") {
      clip.loop = require_loop_choice(file, node, name);
    } else if (key == "retarget") {
      const std::string target = require_string(file, node, name);
      if (target.empty()) fail_at(file, node, name, "must name an ASF skeleton file");
      clip.retarget = resolve(base, target);
      clip.retarget_origin = where(file, node.source()) + ": " + name;
    } else if (key == "retarget_floor") {
      floor_node = &node;
      clip.retarget_floor = require_bool(file, node, name);
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
  const auto missing = [&](std::string_view key) {
    throw ConfigError(
        fmt::format("{}: {}{}: missing (every [[clip]] needs name and motion, and "
                    "skeleton unless the motion is a BVH file)",
                    clip.origin, prefix, key));
  };
  if (clip.name.empty()) missing("name");
  if (clip.motion.empty()) missing("motion");
  if (floor_node != nullptr && clip.retarget.empty())
    fail_at(file, *floor_node, prefix + "retarget_floor",
            "needs `retarget` (the floor constraint is part of retargeting onto another "
            "skeleton)");
  if (motion::is_bvh_path(clip.motion)) {
    if (const toml::node* skeleton = table.get("skeleton"))
      fail_at(file, *skeleton, prefix + "skeleton",
              "a BVH motion carries its skeleton: remove this key");
    if (fps_node != nullptr)
      fail_at(file, *fps_node, prefix + "fps",
              "a BVH motion carries its frame rate (Frame Time): remove this key");
  } else if (clip.skeleton.empty()) {
    missing("skeleton");
  }
  return clip;
}

// The scan's clips after the [[clip]] tables'; a library name that a table also declares is an
// error at the table (which of the two was meant cannot be guessed).
void add_library_clips(const LibrarySettings& library, ServerConfig& config) {
  LibraryScan scan = scan_library(library);
  std::unordered_map<std::string_view, const ClipSpec*> declared;
  for (const ClipSpec& clip : config.clips) declared.emplace(clip.name, &clip);
  for (const ClipSpec& clip : scan.clips)
    if (const auto found = declared.find(clip.name); found != declared.end())
      throw ConfigError(fmt::format(
          "{}: clip \"{}\": the library ({}) serves {} under the same name: rename one",
          found->second->origin, printable_text(clip.name), library.origin, clip.motion.string()));
  for (ClipSpec& clip : scan.clips) config.clips.push_back(std::move(clip));
  config.library_skipped = std::move(scan.skipped);
}

}  // namespace

std::optional<std::string> clip_name_problem(std::string_view name) {
  if (name.empty()) return "must not be empty";
  for (std::size_t at = 0; at < name.size();) {
    const std::size_t length = utf8_sequence_length(name, at);
    if (length == 0)
      return fmt::format("is not valid UTF-8 (byte {} of the name, 0x{:02x})", at + 1,
                         static_cast<unsigned char>(name[at]));
    at += length;
  }
  if (name.size() > kMaxClipNameBytes)
    return fmt::format(
        "is {} bytes long; at most {} are allowed, so that the STATS key "
        "\"clip.NAME.duration_ms\" fits the protocol's 65535-byte strings",
        name.size(), kMaxClipNameBytes);
  return std::nullopt;
}

std::string printable_text(std::string_view text) {
  std::string out;
  for (std::size_t at = 0; at < text.size();) {
    const auto byte = static_cast<unsigned char>(text[at]);
    const std::size_t length = utf8_sequence_length(text, at);
    if (length == 0 || byte < 0x20 || byte == 0x7f) {
      out += fmt::format("\\x{:02x}", byte);
      ++at;
    } else {
      out.append(text.substr(at, length));
      at += length;
    }
  }
  return out;
}

motion::LoopChoice parse_loop_choice(std::string_view text) {
  if (text == "auto") return {.kind = motion::LoopChoice::Kind::automatic};
  if (text == "auto-any") return {.kind = motion::LoopChoice::Kind::automatic_any};
  if (text == "off") return {.kind = motion::LoopChoice::Kind::off};
  const auto bad = [&](std::string_view problem) {
    throw std::invalid_argument(fmt::format(
        "\"{}\": {} (expected \"auto\", \"auto-any\", \"off\" or \"A:B\" frames)", text, problem));
  };
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) bad("not a loop choice");
  const auto frame = [&](std::string_view digits) {
    std::size_t value = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || error != std::errc{} || end != digits.data() + digits.size())
      bad(fmt::format("\"{}\" is not a frame number", digits));
    return value;
  };
  motion::LoopChoice choice{.kind = motion::LoopChoice::Kind::window};
  choice.start_frame = frame(text.substr(0, colon));
  choice.end_frame = frame(text.substr(colon + 1));
  if (choice.end_frame <= choice.start_frame) bad("the end frame must come after the start frame");
  return choice;
}

std::uint32_t connections_per_peer_limit(const ServerConfig& config) noexcept {
  if (config.max_connections_per_peer != 0) return config.max_connections_per_peer;
  const std::uint32_t reserved = config.max_connections >= 16 ? config.max_connections / 8 : 1;
  return config.max_connections > reserved ? config.max_connections - reserved : 1;
}

bool is_valid_log_level(std::string_view level) noexcept {
  for (const char* known : {"trace", "debug", "info", "warn", "error", "critical", "off"})
    if (level == known) return true;
  return false;
}

ServerConfig parse_config(std::string_view text, const std::string& file_name,
                          const std::filesystem::path& base_dir) {
  toml::table root;
  try {
    root = toml::parse(text, file_name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}: {}", where(file_name, e.source()), e.description()));
  }
  ServerConfig config;
  for (auto&& [key, node] : root) {
    if (key == "server" || key == "log") {
      const toml::table* table = node.as_table();
      if (!table) fail_at(file_name, node, key.str(), "expected a table, got " + type_name(node));
      if (key == "server")
        parse_server_table(file_name, base_dir, *table, config);
      else
        parse_log_table(file_name, *table, config);
    } else if (key == "clip") {
      const toml::array* clips = node.as_array();
      if (!clips || !clips->is_array_of_tables())
        fail_at(file_name, node, "clip", "expected an array of tables ([[clip]] sections)");
      for (std::size_t i = 0; i < clips->size(); ++i) {
        ClipSpec clip = parse_clip_table(file_name, base_dir, *clips->get(i)->as_table(), i);
        for (const ClipSpec& other : config.clips)
          if (other.name == clip.name)
            throw ConfigError(
                fmt::format("{}: clip[{}].name: duplicate clip name \"{}\" (first "
                            "declared at {})",
                            clip.origin, i, clip.name, other.origin));
        config.clips.push_back(std::move(clip));
      }
    } else if (key == "library") {
      const toml::table* table = node.as_table();
      if (!table) fail_at(file_name, node, "library", "expected a table, got " + type_name(node));
      config.library = parse_library_table(file_name, base_dir, *table);
    } else if (key == "rig") {
      const toml::table* table = node.as_table();
      if (!table) fail_at(file_name, node, "rig", "expected a table, got " + type_name(node));
      parse_rig_table(file_name, base_dir, *table, config);
    } else if (key == "osc") {
      const toml::array* outputs = node.as_array();
      if (!outputs || !outputs->is_array_of_tables())
        fail_at(file_name, node, "osc", "expected an array of tables ([[osc]] sections)");
      for (std::size_t i = 0; i < outputs->size(); ++i)
        config.osc.push_back(parse_osc_table(file_name, *outputs->get(i)->as_table(), i));
    } else if (key == "dds") {
      const toml::array* outputs = node.as_array();
      if (!outputs || !outputs->is_array_of_tables())
        fail_at(file_name, node, "dds", "expected an array of tables ([[dds]] sections)");
      for (std::size_t i = 0; i < outputs->size(); ++i)
        config.dds.push_back(parse_dds_table(file_name, *outputs->get(i)->as_table(), i));
    } else {
      fail_at(file_name, node, key.str(),
              "unknown key (expected [server], [log], [library], [rig], [[clip]], [[osc]] or "
              "[[dds]])");
    }
  }
  if (config.library) add_library_clips(*config.library, config);
  return config;
}

ServerConfig load_config_file(const std::filesystem::path& path) {
  std::string text;
  try {
    // Regular files only, opened without blocking: a FIFO must not stall a reload.
    text = motion::read_whole_file(path);
  } catch (const motion::ParseError& e) {
    throw ConfigError(fmt::format("{}: config file: {}", path.string(), e.message()));
  }
  return parse_config(text, path.string(), path.parent_path());
}

ClipSpec parse_clip_flag(std::string_view flag) {
  // Quoted printable and cut short: a flag may hold any bytes, errors must stay UTF-8.
  std::string shown = printable_text(flag.substr(0, kShownFlagBytes));
  if (flag.size() > kShownFlagBytes) shown += "...";
  const auto bad = [&](std::string_view problem) {
    throw ConfigError(
        fmt::format("--clip \"{}\": {} (expected NAME=SKEL.asf:MOTION.amc[@fps][>DST.asf] or "
                    "NAME=MOTION.bvh[>DST.asf])",
                    shown, problem));
  };
  ClipSpec clip;
  clip.origin = fmt::format("--clip {}", shown);
  const std::size_t eq = flag.find('=');
  if (eq == std::string_view::npos || eq == 0) bad("missing NAME=");
  clip.name = std::string(flag.substr(0, eq));
  if (const auto problem = clip_name_problem(clip.name)) bad("NAME " + *problem);
  std::string_view files = flag.substr(eq + 1);
  // ">DST.asf": serve the motion retargeted onto DST, like the `retarget` key.
  if (const std::size_t gt = files.rfind('>'); gt != std::string_view::npos) {
    if (gt + 1 == files.size()) bad("missing DST.asf after '>'");
    clip.retarget = std::string(files.substr(gt + 1));
    clip.retarget_origin = clip.origin;
    files = files.substr(0, gt);
  }
  // A BVH file is skeleton, motion and frame rate in one (its path may hold ':' and '@').
  if (motion::is_bvh_path(std::filesystem::path(files))) {
    clip.motion = std::string(files);
    return clip;
  }
  if (const std::size_t at = files.rfind('@'); at != std::string_view::npos) {
    const std::string rate(files.substr(at + 1));
    std::size_t used = 0;
    try {
      clip.fps = std::stod(rate, &used);
    } catch (const std::exception&) {
      bad("fps is not a number");
    }
    if (used != rate.size() || !std::isfinite(clip.fps) || clip.fps <= 0.0)
      bad("fps must be a finite number > 0");
    files = files.substr(0, at);
    if (motion::is_bvh_path(std::filesystem::path(files)))
      bad("a BVH file carries its frame rate (Frame Time): remove @fps");
  }
  const std::size_t colon = files.find(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == files.size())
    bad("missing SKEL.asf:MOTION.amc");
  clip.skeleton = std::string(files.substr(0, colon));
  clip.motion = std::string(files.substr(colon + 1));
  return clip;
}

void merge_clips(std::vector<ClipSpec>& clips, const std::vector<ClipSpec>& overrides) {
  for (const ClipSpec& clip : overrides) {
    bool replaced = false;
    for (ClipSpec& existing : clips) {
      if (existing.name == clip.name) {
        existing = clip;
        replaced = true;
      }
    }
    if (!replaced) clips.push_back(clip);
  }
}

EndpointSpec parse_endpoint(std::string_view text) {
  try {
    return net::parse_endpoint(text, net::Role::listen);
  } catch (const net::EndpointError& error) {
    throw ConfigError(fmt::format("\"{}\": {}", text, error.what()));
  }
}

}  // namespace mocap::daemon
