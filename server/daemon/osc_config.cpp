#include "osc_config.hpp"

#include <cmath>
#include <initializer_list>
#include <string_view>

#include <fmt/format.h>

#include "config.hpp"
#include "config_fields.hpp"
#include "mocap/net/endpoint.hpp"

namespace mocap::daemon {
namespace {

using namespace config_fields;

void check_target(const std::string& file, const toml::node& node, const std::string& key,
                  const std::string& text) {
  net::Endpoint endpoint;
  try {
    endpoint = net::parse_endpoint(text, net::Role::connect);
  } catch (const net::EndpointError& e) {
    fail_at(file, node, key, fmt::format("\"{}\": {}", printable_text(text), e.what()));
  }
  if (endpoint.kind != net::Endpoint::Kind::tcp)
    fail_at(file, node, key,
            fmt::format("\"{}\": OSC goes to a network address (HOST:PORT or [IPV6]:PORT), not a "
                        "Unix socket",
                        printable_text(text)));
}

void check_prefix(const std::string& file, const toml::node& node, const std::string& key,
                  const std::string& prefix) {
  if (prefix.empty()) return;
  // Parts separated by '/', each a valid address part: "show/dancer" is two parts.
  std::size_t begin = 0;
  for (;;) {
    const std::size_t slash = prefix.find('/', begin);
    const std::string part = prefix.substr(begin, slash - begin);
    if (const std::string problem = osc_address_part_problem(part); !problem.empty())
      fail_at(file, node, key,
              fmt::format("\"{}\": part \"{}\" {} (parts are separated by single '/', with none "
                          "at either end)",
                          printable_text(prefix), printable_text(part), problem));
    if (slash == std::string::npos) return;
    begin = slash + 1;
  }
}

}  // namespace

bool osc_built_in() noexcept {
#if MOCAP_HAVE_OSC
  return true;
#else
  return false;
#endif
}

std::string osc_address_part_problem(const std::string& part) {
  if (part.empty()) return "is empty";
  for (const char c : part) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x21 || byte == 0x7f)
      return fmt::format("holds the byte 0x{:02x} (space or control)", byte);
    if (std::string_view("#*,/?[]{}").find(c) != std::string_view::npos)
      return fmt::format("holds '{}', which OSC 1.0 reserves in addresses", c);
  }
  return {};
}

OscSettings parse_osc_table(const std::string& file, const toml::table& table, std::size_t index) {
  OscSettings osc;
  osc.origin =
      fmt::format("{}:{}:{}", file, table.source().begin.line, table.source().begin.column);
  const std::string prefix = fmt::format("osc[{}].", index);
  if (!osc_built_in())
    throw ConfigError(fmt::format(
        "{}: osc[{}]: this mocapd was built without OSC output (CMake option MOCAP_WITH_OSC, "
        "which needs liblo: Debian liblo-dev); remove the [[osc]] block or rebuild",
        osc.origin, index));
  bool has_target = false;
  for (auto&& [key, node] : table) {
    const std::string name = prefix + std::string(key.str());
    const std::string located = where(file, node.source()) + ": " + name;
    if (key == "target") {
      osc.target = require_string(file, node, name);
      check_target(file, node, name, osc.target);
      osc.target_origin = located;
      has_target = true;
    } else if (key == "protocol") {
      osc.protocol = require_choice(file, node, name, {"udp", "tcp"});
    } else if (key == "clip") {
      osc.clip = require_string(file, node, name);
      osc.clip_origin = located;
    } else if (key == "mode") {
      osc.mode = require_choice(file, node, name, {"raw", "fit", "loop"});
      osc.mode_origin = located;
    } else if (key == "rate_hz") {
      osc.rate_hz = require_number(file, node, name);
      if (osc.rate_hz < kMinOscRateHz || osc.rate_hz > kMaxOscRateHz)
        fail_at(
            file, node, name,
            fmt::format("must be in {}..{} Hz, got {}", kMinOscRateHz, kMaxOscRateHz, osc.rate_hz));
    } else if (key == "speed") {
      osc.speed = require_number(file, node, name);
      if (osc.speed <= 0.0 || osc.speed > 100.0)
        fail_at(file, node, name, fmt::format("must be in (0, 100], got {}", osc.speed));
    } else if (key == "repeat") {
      if (!node.is_boolean())
        fail_at(file, node, name, "expected a boolean, got " + type_name(node));
      osc.repeat = node.as_boolean()->get();
    } else if (key == "start_time") {
      osc.start_time = require_number(file, node, name);
      if (osc.start_time < 0.0)
        fail_at(file, node, name, fmt::format("must be >= 0, got {}", osc.start_time));
    } else if (key == "bones") {
      const toml::array* list = node.as_array();
      if (!list) fail_at(file, node, name, "expected an array of strings, got " + type_name(node));
      for (std::size_t i = 0; i < list->size(); ++i) {
        std::string bone = require_string(file, *list->get(i), fmt::format("{}[{}]", name, i));
        for (const std::string& other : osc.bones)
          if (other == bone)
            fail_at(file, *list->get(i), fmt::format("{}[{}]", name, i),
                    fmt::format("bone \"{}\" listed twice", printable_text(bone)));
        osc.bones.push_back(std::move(bone));
      }
      osc.bones_origin = located;
    } else if (key == "kind") {
      osc.kind = require_choice(file, node, name, {"world_transforms", "dof_values"});
    } else if (key == "prefix") {
      osc.prefix = require_string(file, node, name);
      check_prefix(file, node, name, osc.prefix);
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
  if (!has_target)
    throw ConfigError(
        fmt::format("{}: {}target: missing (every [[osc]] needs a target, e.g. \"127.0.0.1:9000\")",
                    osc.origin, prefix));
  // Keys checked against the loaded clips name the block when the key was not given.
  const auto default_origin = [&](std::string& origin, std::string_view key) {
    if (origin.empty()) origin = fmt::format("{}: {}{}", osc.origin, prefix, key);
  };
  default_origin(osc.clip_origin, "clip");
  default_origin(osc.mode_origin, "mode");
  default_origin(osc.bones_origin, "bones");
  return osc;
}

}  // namespace mocap::daemon
