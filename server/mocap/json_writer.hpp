#pragma once
// Minimal streaming JSON writer whose output matches Python's json.dumps with its default
// separators (", " and ": ") and ensure_ascii, so reference files can be compared byte for byte.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "mocap/jsontext/json_text.hpp"

namespace mocap::cli {

using jsontext::format_double;
using jsontext::json_quote;

class JsonWriter {
 public:
  JsonWriter() = default;

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  // Inside an object: the next value's key.
  JsonWriter& key(std::string_view name);

  JsonWriter& value(double number);
  JsonWriter& value(std::int64_t number);
  JsonWriter& value(std::uint64_t number);
  JsonWriter& value(int number) { return value(static_cast<std::int64_t>(number)); }
  JsonWriter& value(bool flag);
  JsonWriter& value(std::string_view text);
  JsonWriter& value(const char* text) { return value(std::string_view(text)); }
  JsonWriter& null();
  JsonWriter& value(const glm::dvec3& v);  // [x, y, z]

  // The text so far; complete once every begin_* has been closed.
  const std::string& str() const noexcept { return out_; }
  bool complete() const noexcept { return open_.empty() && wrote_top_level_; }

 private:
  void before_value();

  struct Scope {
    bool is_object;
    bool empty = true;
    bool expecting_value = false;  // objects: a key was written
  };
  std::string out_;
  std::vector<Scope> open_;
  bool wrote_top_level_ = false;
};

}  // namespace mocap::cli
