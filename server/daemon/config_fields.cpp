#include "config_fields.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "config.hpp"

namespace mocap::daemon::config_fields {

std::string where(const std::string& file, const toml::source_region& region) {
  return fmt::format("{}:{}:{}", file, region.begin.line, region.begin.column);
}

void fail_at(const std::string& file, const toml::node& node, std::string_view key,
             std::string_view problem) {
  throw ConfigError(fmt::format("{}: {}: {}", where(file, node.source()), key, problem));
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string:
      return "string";
    case toml::node_type::integer:
      return "integer";
    case toml::node_type::floating_point:
      return "float";
    case toml::node_type::boolean:
      return "boolean";
    case toml::node_type::array:
      return "array";
    case toml::node_type::table:
      return "table";
    default:
      return "date/time";
  }
}

std::string require_string(const std::string& file, const toml::node& node, std::string_view key) {
  if (!node.is_string()) fail_at(file, node, key, "expected a string, got " + type_name(node));
  return node.as_string()->get();
}

double require_number(const std::string& file, const toml::node& node, std::string_view key) {
  if (!node.is_number()) fail_at(file, node, key, "expected a number, got " + type_name(node));
  const double value = node.value<double>().value_or(0.0);
  if (!std::isfinite(value)) fail_at(file, node, key, "must be finite");
  return value;
}

bool require_bool(const std::string& file, const toml::node& node, std::string_view key) {
  if (!node.is_boolean()) fail_at(file, node, key, "expected a boolean, got " + type_name(node));
  return node.as_boolean()->get();
}

std::uint32_t require_uint(const std::string& file, const toml::node& node, std::string_view key,
                           std::int64_t min, std::int64_t max) {
  if (!node.is_integer()) fail_at(file, node, key, "expected an integer, got " + type_name(node));
  const std::int64_t value = node.as_integer()->get();
  if (value < min || value > max)
    fail_at(file, node, key, fmt::format("must be in {}..{}, got {}", min, max, value));
  return static_cast<std::uint32_t>(value);
}

std::string require_choice(const std::string& file, const toml::node& node, std::string_view key,
                           std::initializer_list<std::string_view> choices) {
  std::string value = require_string(file, node, key);
  std::string list;
  for (std::string_view choice : choices) {
    if (value == choice) return value;
    list += (list.empty() ? "" : ", ") + std::string(choice);
  }
  fail_at(file, node, key,
          fmt::format("must be one of {}; got \"{}\"", list, printable_text(value)));
}

namespace {

// Positive and finite; a number of either TOML type.
double require_positive(const std::string& file, const toml::node& node, std::string_view key) {
  if (!node.is_number()) fail_at(file, node, key, "expected a number, got " + type_name(node));
  const double value = node.value<double>().value_or(0.0);
  if (!std::isfinite(value) || value <= 0.0)
    fail_at(file, node, key, fmt::format("must be finite and > 0, got {}", value));
  return value;
}

}  // namespace

double require_clip_fps(const std::string& file, const toml::node& node, std::string_view key) {
  return require_positive(file, node, key);
}

double require_fit_tolerance(const std::string& file, const toml::node& node,
                             std::string_view key) {
  return require_positive(file, node, key);
}

motion::LoopChoice require_loop_choice(const std::string& file, const toml::node& node,
                                       std::string_view key) {
  const std::string text = require_string(file, node, key);
  try {
    return parse_loop_choice(text);
  } catch (const std::invalid_argument& e) {
    fail_at(file, node, key, e.what());
  }
}

}  // namespace mocap::daemon::config_fields
