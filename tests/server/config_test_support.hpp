#pragma once
// Shared by the mocapd config tests (test_config.cpp, test_rig_config.cpp, test_osc_config.cpp,
// test_dds_config.cpp): the located error of a config text, the text of
// config/mocapd.reference.toml and its commented-out blocks, and mocapd's refusal to start.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "config.hpp"

namespace mocap::daemon {

// parse_config's error for `text` read as "test.toml", or "(no error)".
inline std::string error_of(const std::string& text) {
  try {
    parse_config(text, "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// The reference config's text; a test failure (and "") when it cannot be read.
inline std::string reference_config_text() {
  std::ifstream in(MOCAP_REFERENCE_CONFIG_PATH, std::ios::binary);
  EXPECT_TRUE(in) << "cannot read " << MOCAP_REFERENCE_CONFIG_PATH;
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The reference config documents an optional array block as commented-out lines after a
// "# [[NAME]]" line ("# key = value  # why"): that block uncommented, from "[[NAME]]" to the
// first line that is not a comment; a test failure (and "") when there is none.
inline std::string reference_block(const std::string& name) {
  std::istringstream in(reference_config_text());
  const std::string header = "[[" + name + "]]";
  std::string block;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "# " + header) {
      inside = true;
      block = header + "\n";
      continue;
    }
    if (!inside) continue;
    if (!line.starts_with("# ")) break;
    block += line.substr(2) + "\n";
  }
  EXPECT_TRUE(inside) << "no \"# " << header << "\" block in the reference config";
  return block;
}

// mocapd's output and exit status for `text` written to a file named `file_name` after a
// [server] section listening on a free loopback port (so the text starts on line 4), wrong in
// a way only the loaded clips or the host show. `timeout` ends a mocapd that wrongly starts.
inline test::CommandResult run_mocapd_with_config(const std::string& file_name,
                                                  const std::string& text) {
  const std::filesystem::path dir = test::make_temp_dir("mocapd-config-");
  const std::filesystem::path config = dir / file_name;
  std::ofstream(config) << "[server]\nlisten = [\"127.0.0.1:0\"]\n\n" << text;
  test::CommandResult result =
      test::run_command({"/usr/bin/timeout", "20", MOCAPD_PATH, "--config", config.string()});
  std::filesystem::remove_all(dir);
  return result;
}

// mocapd refuses to start (exit status 2) with the configuration error `expected`, located in
// `file_name` ("FILE:LINE:COLUMN: ...").
inline void expect_startup_error(const std::string& file_name, const std::string& text,
                                 const std::string& expected) {
  const test::CommandResult result = run_mocapd_with_config(file_name, text);
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("configuration error: "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find(file_name + ":" + expected), std::string::npos) << result.err;
}

}  // namespace mocap::daemon
