#include "mocap/jsontext/json_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <system_error>

namespace mocap::jsontext {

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

}  // namespace mocap::jsontext
