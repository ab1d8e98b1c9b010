// The generated version header against the sources it is made from: the protocol version CMake
// read from wire.hpp must be the one the protocol library speaks, and --version's text must have
// the documented three lines.

#include <string>

#include <gtest/gtest.h>

#include "mocap/protocol/wire.hpp"
#include "mocap/version/version.hpp"

namespace mocap::test {
namespace {

static_assert(version::kProtocolVersion == protocol::kProtocolVersion,
              "common/version read another protocol version than wire.hpp defines");

TEST(Version, TextNamesProgramVersionProtocolAndGitDescription) {
  const std::string text = version::version_text("mocapd");
  EXPECT_EQ(text, "mocapd " + std::string(version::kVersion) + "\nprotocol version " +
                      std::to_string(protocol::kProtocolVersion) + "\ngit " +
                      std::string(version::git_description()));
  EXPECT_NE(text.back(), '\n') << "CLI11 adds the final newline";
}

TEST(Version, VersionIsMajorMinorPatch) {
  const std::string_view v = version::kVersion;
  int dots = 0;
  for (const char c : v) {
    if (c == '.')
      ++dots;
    else
      EXPECT_TRUE(c >= '0' && c <= '9') << v;
  }
  EXPECT_EQ(dots, 2) << v;
}

TEST(Version, GitDescriptionIsOneNonEmptyLine) {
  const std::string_view description = version::git_description();
  EXPECT_FALSE(description.empty());
  EXPECT_EQ(description.find('\n'), std::string_view::npos);
}

}  // namespace
}  // namespace mocap::test
