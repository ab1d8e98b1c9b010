#pragma once
// Private helpers shared by the ASF and AMC readers and writers: line splitting, tokenising
// and number conversion on string_views, so parsing never allocates per token.

#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>

#include "ascii.hpp"

namespace mocap::motion::detail {

// Space, tab and the stray '\r' of CRLF files all separate tokens.
constexpr bool is_blank(char c) noexcept {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

std::string_view trim(std::string_view text) noexcept;

// One line of text with its 1-based number, without the line terminator.
struct TextLine {
  std::string_view text;
  int number = 0;
};

// Splits text on '\n' (CRLF and a missing final newline are fine).
class LineReader {
 public:
  explicit LineReader(std::string_view text) noexcept : text_(text) {}

  bool next(TextLine& line) noexcept {
    if (pos_ >= text_.size()) return false;
    const char* start = text_.data() + pos_;
    const std::size_t remaining = text_.size() - pos_;
    const void* newline = std::memchr(start, '\n', remaining);
    const std::size_t length =
        newline ? static_cast<std::size_t>(static_cast<const char*>(newline) - start) : remaining;
    line.text = std::string_view(start, length);
    line.number = ++line_number_;
    pos_ += length + 1;
    return true;
  }

  // Number of the last line returned (0 before the first).
  int line_number() const noexcept { return line_number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  int line_number_ = 0;
};

// Whitespace-separated tokens of one line; a token starting with '#' ends the line.
class TokenCursor {
 public:
  explicit TokenCursor(std::string_view line) noexcept : line_(line) {}

  // The next token, or an empty view at the end of the line.
  std::string_view next() noexcept {
    skip_blanks();
    if (pos_ >= line_.size() || line_[pos_] == '#') return {};
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !is_blank(line_[pos_])) ++pos_;
    return line_.substr(start, pos_ - start);
  }

  bool at_end() noexcept {
    skip_blanks();
    return pos_ >= line_.size() || line_[pos_] == '#';
  }

  // Everything after the current position, trimmed (free text such as `:name`).
  std::string_view rest() const noexcept { return trim(line_.substr(pos_)); }

  // 1-based column of a token returned by next() (or any view into the line).
  int column_of(std::string_view token) const noexcept {
    return static_cast<int>(token.data() - line_.data()) + 1;
  }
  // Column just past the last non-blank character: where a missing token was expected.
  int end_column() const noexcept;

  std::size_t position() const noexcept { return pos_; }
  std::string_view line() const noexcept { return line_; }

 private:
  void skip_blanks() noexcept {
    while (pos_ < line_.size() && is_blank(line_[pos_])) ++pos_;
  }

  std::string_view line_;
  std::size_t pos_ = 0;
};

enum class NumberStatus { ok, not_a_number, not_finite, out_of_range };

// The whole token must be a decimal number ("1.9e-015", "+3", "-0"); inf/nan give
// not_finite with `value` still set, so callers that allow infinite limits can accept them.
NumberStatus parse_double(std::string_view token, double& value) noexcept;
bool parse_int(std::string_view token, int& value) noexcept;

// Error text for a token that parse_double refused, e.g.
// "non-finite value 'nan' for bone length (NaN and inf are not allowed)".
std::string describe_bad_number(NumberStatus status, std::string_view token,
                                std::string_view expected);

// A token quoted for an error message: 'abc', cut after 40 bytes (whole characters), control
// bytes and bytes that are not UTF-8 escaped as \xNN, so the text is always valid UTF-8.
std::string quote_token(std::string_view token);

// Shortest text that parses back to the identical double (std::to_chars).
void append_double(std::string& out, double value);

}  // namespace mocap::motion::detail
