// The JUnit writer of mocap-conformance (clients/conformance/junit_report.cpp) on its own:
// reasons that hold XML's special characters, control characters and bytes that are not UTF-8
// (a server's error text may contain anything) must still make well-formed XML.

#include <string>

#include <gtest/gtest.h>

#include "junit_report.hpp"

namespace mocap::conformance {
namespace {

TEST(JunitXmlEscape, SpecialCharactersBecomeEntities) {
  EXPECT_EQ(xml_escape(R"(a<b & "c" > 'd')"), "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;");
  EXPECT_EQ(xml_escape("line 1\nline 2\ttab\r"), "line 1&#10;line 2&#9;tab&#13;");
}

TEST(JunitXmlEscape, WellFormedUtf8IsKept) {
  EXPECT_EQ(xml_escape("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xB5"),
            "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xB5");
}

TEST(JunitXmlEscape, WhatXmlCannotHoldBecomesTheReplacementCharacter) {
  const std::string replacement = "\xEF\xBF\xBD";
  EXPECT_EQ(xml_escape(std::string("nul\0end", 7)), "nul" + replacement + "end");
  EXPECT_EQ(xml_escape("\x1B[0m"), replacement + "[0m");
  EXPECT_EQ(xml_escape("latin-1 \xE9t\xE9"), "latin-1 " + replacement + "t" + replacement);
  EXPECT_EQ(xml_escape("cut \xE2\x82"), "cut " + replacement + replacement);
  EXPECT_EQ(xml_escape("overlong \xC0\xAF"), "overlong " + replacement + replacement);
  EXPECT_EQ(xml_escape("surrogate \xED\xA0\x80"),
            "surrogate " + replacement + replacement + replacement);
}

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
