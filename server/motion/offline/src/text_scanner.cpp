#include "text_scanner.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "utf8.hpp"

namespace mocap::motion::detail {

std::string_view trim(std::string_view text) noexcept {
  std::size_t begin = 0;
  std::size_t end = text.size();
  while (begin < end && is_blank(text[begin])) ++begin;
  while (end > begin && is_blank(text[end - 1])) --end;
  return text.substr(begin, end - begin);
}

namespace {}  // namespace

int TokenCursor::end_column() const noexcept {
  std::size_t end = line_.size();
  while (end > 0 && is_blank(line_[end - 1])) --end;
  return static_cast<int>(end) + 1;
}

NumberStatus parse_double(std::string_view token, double& value) noexcept {
  const char* first = token.data();
  const char* const last = first + token.size();
  // from_chars rejects an explicit '+', which some writers emit; "+-1" stays invalid.
  if (first != last && *first == '+') {
    ++first;
    if (first != last && *first == '-') return NumberStatus::not_a_number;
  }
  if (first == last) return NumberStatus::not_a_number;
  const auto [end, error] = std::from_chars(first, last, value, std::chars_format::general);
  if (error == std::errc::result_out_of_range && end == last) return NumberStatus::out_of_range;
  if (error != std::errc{} || end != last) return NumberStatus::not_a_number;
  if (!std::isfinite(value)) return NumberStatus::not_finite;
  return NumberStatus::ok;
}

bool parse_int(std::string_view token, int& value) noexcept {
  const char* first = token.data();
  const char* const last = first + token.size();
  if (first != last && *first == '+') {
    ++first;
    if (first != last && *first == '-') return false;
  }
  if (first == last) return false;
  const auto [end, error] = std::from_chars(first, last, value);
  return error == std::errc{} && end == last;
}

std::string describe_bad_number(NumberStatus status, std::string_view token,
                                std::string_view expected) {
  const std::string what = quote_token(token) + " for " + std::string(expected);
  switch (status) {
    case NumberStatus::ok:
      break;
    case NumberStatus::not_a_number:
      return "non-numeric value " + what;
    case NumberStatus::not_finite:
      return "non-finite value " + what + " (NaN and inf are not allowed)";
    case NumberStatus::out_of_range:
      return "number out of double range " + what;
  }
  return "bad number " + what;
}

std::string quote_token(std::string_view token) {
  constexpr std::size_t kMaxShown = 40;
  constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  std::size_t i = 0;
  // Whole UTF-8 characters only, and bytes that are not UTF-8 escaped, so that the message is
  // always valid UTF-8 (it may end up in an ERROR text on the wire).
  while (i < token.size()) {
    const auto byte = static_cast<unsigned char>(token[i]);
    const std::size_t length = utf8_sequence_length(token, i);
    if (i + (length == 0 ? 1 : length) > kMaxShown) break;
    if (length == 0 || byte < 0x20 || byte == 0x7f) {
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
      ++i;
    } else {
      out.append(token.substr(i, length));
      i += length;
    }
  }
  if (i < token.size()) out += "...";
  out += '\'';
  return out;
}

void append_double(std::string& out, double value) {
  char buffer[32];  // the shortest form of any double fits in 24 characters
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace mocap::motion::detail
