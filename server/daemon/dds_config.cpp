#include "dds_config.hpp"

#include <string_view>

#include <fmt/format.h>

#include "config.hpp"
#include "config_fields.hpp"

namespace mocap::daemon {
namespace {

using namespace config_fields;

bool is_token_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_token_char(char c) { return is_token_start(c) || (c >= '0' && c <= '9'); }

// A TF frame id: tf2 refuses an empty one and one that starts with '/'; a control byte or a
// space would make it unreadable in every tool.
void check_frame(const std::string& file, const toml::node& node, const std::string& key,
                 const std::string& frame, bool may_be_empty) {
  if (frame.empty()) {
    if (!may_be_empty) fail_at(file, node, key, "must not be empty");
    return;
  }
  if (frame.front() == '/')
    fail_at(file, node, key,
            fmt::format("\"{}\": tf2 frame ids do not start with '/'", printable_text(frame)));
  for (const char c : frame) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x21 || byte == 0x7f)
      fail_at(file, node, key,
              fmt::format("\"{}\": holds the byte 0x{:02x} (space or control)",
                          printable_text(frame), byte));
  }
}

}  // namespace

bool dds_built_in() noexcept {
#if MOCAP_HAVE_DDS
  return true;
#else
  return false;
#endif
}

std::string ros_tokens_problem(const std::string& text) {
  if (text.empty()) return "is empty";
  std::size_t begin = 0;
  for (;;) {
    const std::size_t slash = text.find('/', begin);
    const std::string_view token = std::string_view(text).substr(begin, slash - begin);
    if (token.empty())
      return "has an empty part (parts are separated by single '/', none at the ends)";
    if (!is_token_start(token.front()))
      return fmt::format("has the part \"{}\", which does not start with a letter or '_'",
                         printable_text(token));
    for (const char c : token)
      if (!is_token_char(c))
        return fmt::format("has the part \"{}\", with a byte outside [A-Za-z0-9_]",
                           printable_text(token));
    if (slash == std::string::npos) return {};
    begin = slash + 1;
  }
}

DdsSettings parse_dds_table(const std::string& file, const toml::table& table, std::size_t index) {
  DdsSettings dds;
  dds.origin =
      fmt::format("{}:{}:{}", file, table.source().begin.line, table.source().begin.column);
  const std::string prefix = fmt::format("dds[{}].", index);
  if (!dds_built_in())
    throw ConfigError(fmt::format(
        "{}: dds[{}]: this mocapd was built without DDS output (CMake option MOCAP_WITH_DDS, "
        "which needs Cyclone DDS: Debian cyclonedds-dev and cyclonedds-tools); remove the "
        "[[dds]] block or rebuild",
        dds.origin, index));
  if (index >= kMaxDdsPublications)
    throw ConfigError(fmt::format("{}: dds[{}]: at most {} [[dds]] blocks are served", dds.origin,
                                  index, kMaxDdsPublications));
  for (auto&& [key, node] : table) {
    const std::string name = prefix + std::string(key.str());
    const std::string located = where(file, node.source()) + ": " + name;
    if (key == "clip") {
      dds.clip = require_string(file, node, name);
      dds.clip_origin = located;
    } else if (key == "mode") {
      dds.mode = require_choice(file, node, name, {"raw", "fit", "loop"});
      dds.mode_origin = located;
    } else if (key == "rate_hz") {
      dds.rate_hz = require_number(file, node, name);
      if (!(dds.rate_hz > 0.0) || dds.rate_hz > kMaxDdsRateHz)
        fail_at(file, node, name,
                fmt::format("must be in (0, {}] Hz, got {}", kMaxDdsRateHz, dds.rate_hz));
    } else if (key == "speed") {
      dds.speed = require_number(file, node, name);
      if (dds.speed <= 0.0 || dds.speed > 100.0)
        fail_at(file, node, name, fmt::format("must be in (0, 100], got {}", dds.speed));
    } else if (key == "repeat") {
      dds.repeat = require_bool(file, node, name);
    } else if (key == "start_time") {
      dds.start_time = require_number(file, node, name);
      if (dds.start_time < 0.0)
        fail_at(file, node, name, fmt::format("must be >= 0, got {}", dds.start_time));
    } else if (key == "domain_id") {
      dds.domain_id = require_uint(file, node, name, 0, kMaxDdsDomainId);
    } else if (key == "namespace") {
      dds.ros_namespace = require_string(file, node, name);
      if (!dds.ros_namespace.empty())
        if (const std::string problem = ros_tokens_problem(dds.ros_namespace); !problem.empty())
          fail_at(file, node, name,
                  fmt::format("\"{}\" {} (a ROS 2 namespace such as \"robot1\" or \"lab/dancer\")",
                              printable_text(dds.ros_namespace), problem));
      dds.namespace_origin = located;
    } else if (key == "world_frame") {
      dds.world_frame = require_string(file, node, name);
      check_frame(file, node, name, dds.world_frame, false);
      dds.world_frame_origin = located;
    } else if (key == "frame_id") {
      dds.frame_id = require_string(file, node, name);
      check_frame(file, node, name, dds.frame_id, true);
    } else if (key == "frame_prefix") {
      dds.frame_prefix = require_string(file, node, name);
      check_frame(file, node, name, dds.frame_prefix, true);
    } else if (key == "tf") {
      dds.tf = require_choice(file, node, name, {"bones", "root", "off"});
    } else if (key == "interface") {
      dds.interface = require_string(file, node, name);
      dds.interface_origin = located;
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
  // Keys checked against the loaded clips name the block when the key was not given.
  const auto default_origin = [&](std::string& origin, std::string_view key) {
    if (origin.empty()) origin = fmt::format("{}: {}{}", dds.origin, prefix, key);
  };
  default_origin(dds.clip_origin, "clip");
  default_origin(dds.mode_origin, "mode");
  default_origin(dds.interface_origin, "interface");
  default_origin(dds.world_frame_origin, "world_frame");
  default_origin(dds.namespace_origin, "namespace");
  return dds;
}

}  // namespace mocap::daemon
