#pragma once
// Reading one TOML value of mocapd's config: the type and range checks every section shares,
// and the located error (`FILE:LINE:COLUMN: KEY: problem`, a ConfigError) each check raises.

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "mocap/motion/loop_choice.hpp"

namespace mocap::daemon::config_fields {

// "FILE:LINE:COLUMN" of where a region starts.
std::string where(const std::string& file, const toml::source_region& region);
// Throws ConfigError "FILE:LINE:COLUMN: KEY: PROBLEM" at the node.
[[noreturn]] void fail_at(const std::string& file, const toml::node& node, std::string_view key,
                          std::string_view problem);
// "string", "integer", "float", ... as errors name a value's type.
std::string type_name(const toml::node& node);

std::string require_string(const std::string& file, const toml::node& node, std::string_view key);
// Any finite number (integers too).
double require_number(const std::string& file, const toml::node& node, std::string_view key);
bool require_bool(const std::string& file, const toml::node& node, std::string_view key);
// An integer in [min, max].
std::uint32_t require_uint(const std::string& file, const toml::node& node, std::string_view key,
                           std::int64_t min, std::int64_t max);
// A string that is one of `choices`; the error lists them and quotes the value printably.
std::string require_choice(const std::string& file, const toml::node& node, std::string_view key,
                           std::initializer_list<std::string_view> choices);

// The clip keys a [[clip]] table and [library] share: `fps` (finite, > 0), `fit_tolerance`
// (finite, > 0) and `loop` (parse_loop_choice).
double require_clip_fps(const std::string& file, const toml::node& node, std::string_view key);
double require_fit_tolerance(const std::string& file, const toml::node& node, std::string_view key);
motion::LoopChoice require_loop_choice(const std::string& file, const toml::node& node,
                                       std::string_view key);

}  // namespace mocap::daemon::config_fields
