#pragma once
// Shared by the mocapd config tests (test_config.cpp, test_rig_config.cpp): the located error
// of a config text, and the text of config/mocapd.reference.toml.

#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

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

}  // namespace mocap::daemon
