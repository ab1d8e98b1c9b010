// The JUnit writer of mocap-conformance (clients/conformance/junit_report.cpp) on its own; its
// escaping is mocap::xmltext's (tests/common/xmltext).

#include <string>

#include <gtest/gtest.h>

#include "junit_report.hpp"

namespace mocap::conformance {
namespace {

TEST(JunitXml, CountsAndOneElementPerCase) {
  RunReport report{.server = "unix:/run/m.sock",
                   .timestamp = "2026-01-31T12:00:00Z",
                   .seconds = 1.5,
                   .cases = {{"handshake", Outcome::passed, "", 0.25},
                             {"query_fk", Outcome::failed, "tip <1> off by 2 (SPEC 4.2)", 1.0},
                             {"rig_deadman", Outcome::skipped, "needs --allow-motion", 0.0}}};
  const std::string xml = junit_xml(report);
  EXPECT_NE(xml.find(R"(<testsuite name="mocap-conformance" tests="3" failures="1" errors="0" )"
                     R"(skipped="1" time="1.500" timestamp="2026-01-31T12:00:00Z">)"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find(R"(<testcase name="handshake" classname="mocap-conformance" time="0.250"/>)"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find(R"x(<failure message="tip &lt;1&gt; off by 2 (SPEC 4.2)" type="failure">)x"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find(R"(<skipped message="needs --allow-motion"/>)"), std::string::npos) << xml;
  EXPECT_NE(xml.find(R"(<property name="server" value="unix:/run/m.sock"/>)"), std::string::npos)
      << xml;
}

}  // namespace
}  // namespace mocap::conformance
