#include "mocap/motion/parse_error.hpp"

#include <utility>

namespace mocap::motion {

std::string format_location(const SourceLocation& where) {
  std::string text = where.file;
  if (where.line > 0) {
    text += ':';
    text += std::to_string(where.line);
    if (where.column > 0) {
      text += ':';
      text += std::to_string(where.column);
    }
  }
  return text;
}

ParseError::ParseError(SourceLocation where, const std::string& message)
    : std::runtime_error(format_location(where) + ": " + message),
      where_(std::move(where)),
      message_(message) {}

}  // namespace mocap::motion
