#pragma once
// Access to ../shared/data (real CMU clips and FK references). Tests that need it call
// MOCAP_REQUIRE_SHARED_DATA() and are skipped with a clear message when it is absent.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace mocap::test {

inline std::filesystem::path shared_data_dir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DATA_DIR"); env && *env) return env;
  return MOCAP_SHARED_DATA_DIR;
}

inline bool have_shared_data() {
  return std::filesystem::is_directory(shared_data_dir() / "mocap");
}

inline std::filesystem::path shared_mocap(const std::string& relative) {
  return shared_data_dir() / "mocap" / relative;
}

}  // namespace mocap::test

#define MOCAP_REQUIRE_SHARED_DATA()                                                        \
  do {                                                                                     \
    if (!::mocap::test::have_shared_data())                                                \
      GTEST_SKIP() << "shared test data not found at " << ::mocap::test::shared_data_dir() \
                   << " (set MOCAP_SHARED_DATA_DIR); skipping";                            \
  } while (0)
