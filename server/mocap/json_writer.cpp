#include "json_writer.hpp"

#include <stdexcept>

namespace mocap::cli {

void JsonWriter::before_value() {
  if (open_.empty()) {
    if (wrote_top_level_) throw std::logic_error("JsonWriter: second top-level value");
    wrote_top_level_ = true;
    return;
  }
  Scope& scope = open_.back();
  if (scope.is_object) {
    if (!scope.expecting_value) throw std::logic_error("JsonWriter: object value without key");
    scope.expecting_value = false;
    return;
  }
  if (!scope.empty) out_ += ", ";
  scope.empty = false;
}

JsonWriter& JsonWriter::key(std::string_view name) {
  if (open_.empty() || !open_.back().is_object || open_.back().expecting_value)
    throw std::logic_error("JsonWriter: key outside an object");
  Scope& scope = open_.back();
  if (!scope.empty) out_ += ", ";
  scope.empty = false;
  scope.expecting_value = true;
  out_ += json_quote(name);
  out_ += ": ";
  return *this;
}

JsonWriter& JsonWriter::begin_object() {
  before_value();
  out_ += '{';
  open_.push_back({.is_object = true});
  return *this;
}

JsonWriter& JsonWriter::end_object() {
  if (open_.empty() || !open_.back().is_object || open_.back().expecting_value)
    throw std::logic_error("JsonWriter: unbalanced end_object");
  open_.pop_back();
  out_ += '}';
  return *this;
}

JsonWriter& JsonWriter::begin_array() {
  before_value();
  out_ += '[';
  open_.push_back({.is_object = false});
  return *this;
}

JsonWriter& JsonWriter::end_array() {
  if (open_.empty() || open_.back().is_object)
    throw std::logic_error("JsonWriter: unbalanced end_array");
  open_.pop_back();
  out_ += ']';
  return *this;
}

JsonWriter& JsonWriter::value(double number) {
  before_value();
  out_ += format_double(number);
  return *this;
}

JsonWriter& JsonWriter::value(std::int64_t number) {
  before_value();
  out_ += std::to_string(number);
  return *this;
}

JsonWriter& JsonWriter::value(std::uint64_t number) {
  before_value();
  out_ += std::to_string(number);
  return *this;
}

JsonWriter& JsonWriter::value(bool flag) {
  before_value();
  out_ += flag ? "true" : "false";
  return *this;
}

JsonWriter& JsonWriter::value(std::string_view text) {
  before_value();
  out_ += json_quote(text);
  return *this;
}

JsonWriter& JsonWriter::null() {
  before_value();
  out_ += "null";
  return *this;
}

JsonWriter& JsonWriter::value(const glm::dvec3& v) {
  begin_array();
  value(v.x);
  value(v.y);
  value(v.z);
  return end_array();
}

}  // namespace mocap::cli
