#pragma once
// Errors raised while reading Acclaim files: always name the file, line and column.

#include <stdexcept>
#include <string>

namespace mocap::motion {

struct SourceLocation {
  std::string file;  // as given by the caller ("<memory>" for in-memory text)
  int line = 0;      // 1-based; 0 when the error concerns the whole file
  int column = 0;    // 1-based; 0 when the error concerns the whole line
};

class ParseError : public std::runtime_error {
 public:
  ParseError(SourceLocation where, const std::string& message);

  const SourceLocation& where() const noexcept { return where_; }
  // The message without the "file:line:column: " prefix.
  const std::string& message() const noexcept { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

// "file:line:column: message", omitting zero line/column parts.
std::string format_location(const SourceLocation& where);

}  // namespace mocap::motion
