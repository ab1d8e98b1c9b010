#pragma once
// Loading and validating rig files (TOML). Every error names file:line:column and the key.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig {

class RigFileError : public std::runtime_error {
 public:
  RigFileError(std::string file, int line, int column, std::string key, std::string message);

  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }               // 1-based; 0 when unknown
  int column() const noexcept { return column_; }           // 1-based; 0 when unknown
  const std::string& key() const noexcept { return key_; }  // dotted path, e.g. actuators[2].scale
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_;
  std::string message_;
};

// Parses rig TOML text; `source_name` is used in error messages.
RigConfig parse_rig(std::string_view toml_text, const std::string& source_name = "<memory>");
RigConfig load_rig_file(const std::filesystem::path& path);

}  // namespace mocap::rig
