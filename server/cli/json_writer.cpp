#include "json_writer.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <system_error>

namespace mocap::cli {

std::string format_double(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "Infinity" : "-Infinity";

  // Shortest round-trip digits in scientific form, e.g. "-1.2345e+02".
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific);
  if (result.ec != std::errc{}) throw std::logic_error("format_double: to_chars failed");
  const std::string_view scientific(buffer, static_cast<std::size_t>(result.ptr - buffer));

  const std::size_t e_pos = scientific.find('e');
  const bool negative = scientific.front() == '-';
  std::string digits;
  for (const char c : scientific.substr(0, e_pos))
    if (c >= '0' && c <= '9') digits += c;
  int exponent = 0;
  const std::string_view exponent_text = scientific.substr(e_pos + 1);
  std::from_chars(exponent_text.data() + (exponent_text.front() == '+' ? 1 : 0),
                  exponent_text.data() + exponent_text.size(), exponent);

  // Python's repr switches to exponent notation outside 1e-4 <= |x| < 1e16.
  if (exponent < -4 || exponent >= 16) return std::string(scientific);

  std::string text = negative ? "-" : "";
  const int digit_count = static_cast<int>(digits.size());
  if (exponent < 0) {
    text += "0.";
    text.append(static_cast<std::size_t>(-exponent - 1), '0');
    text += digits;
  } else if (exponent + 1 >= digit_count) {
    text += digits;
    text.append(static_cast<std::size_t>(exponent + 1 - digit_count), '0');
    text += ".0";
  } else {
    text += digits.substr(0, static_cast<std::size_t>(exponent + 1));
    text += '.';
    text += digits.substr(static_cast<std::size_t>(exponent + 1));
  }
  return text;
}

namespace {

void append_unicode_escape(std::string& out, unsigned code_unit) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "\\u%04x", code_unit & 0xFFFFu);
  out += buffer;
}

// Decodes one UTF-8 sequence at text[i]; returns the code point (U+FFFD when malformed) and
// advances i past it.
unsigned decode_utf8(std::string_view text, std::size_t& i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned lead = byte(i);
  int extra = 0;
  unsigned code = 0;
  if (lead >= 0xF0 && lead <= 0xF4) {
    extra = 3;
    code = lead & 0x07u;
  } else if (lead >= 0xE0 && lead < 0xF0) {
    extra = 2;
    code = lead & 0x0Fu;
  } else if (lead >= 0xC2 && lead < 0xE0) {
    extra = 1;
    code = lead & 0x1Fu;
  } else {
    ++i;
    return 0xFFFD;
  }
  if (i + static_cast<std::size_t>(extra) >= text.size()) {
    ++i;
    return 0xFFFD;
  }
  for (int k = 1; k <= extra; ++k) {
    const unsigned next = byte(i + static_cast<std::size_t>(k));
    if ((next & 0xC0u) != 0x80u) {
      ++i;
      return 0xFFFD;
    }
    code = (code << 6) | (next & 0x3Fu);
  }
  i += static_cast<std::size_t>(extra) + 1;
  return code;
}

}  // namespace

std::string json_quote(std::string_view text) {
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80) {
      const unsigned code = decode_utf8(text, i);
      if (code >= 0x10000) {
        const unsigned v = code - 0x10000;
        append_unicode_escape(out, 0xD800 + (v >> 10));
        append_unicode_escape(out, 0xDC00 + (v & 0x3FFu));
      } else {
        append_unicode_escape(out, code);
      }
      continue;
    }
    ++i;
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (c < 0x20 || c == 0x7F) {
          append_unicode_escape(out, c);
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
  return out;
}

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
