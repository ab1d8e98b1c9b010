// XML escaping (common/xmltext): text that holds XML's special characters, control characters
// and bytes that are not UTF-8 (a server's error text, a bone name may contain anything) must
// still make well-formed XML.

#include <mocap/xmltext/xml_text.hpp>

#include <string>

#include <gtest/gtest.h>

namespace mocap::xmltext {
namespace {

TEST(XmlEscape, SpecialCharactersBecomeEntities) {
  EXPECT_EQ(xml_escape(R"(a<b & "c" > 'd')"), "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;");
  EXPECT_EQ(xml_escape("line 1\nline 2\ttab\r"), "line 1&#10;line 2&#9;tab&#13;");
}

TEST(XmlEscape, WellFormedUtf8IsKept) {
  EXPECT_EQ(xml_escape("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xB5"),
            "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xB5");
}

TEST(XmlEscape, WhatXmlCannotHoldBecomesTheReplacementCharacter) {
  const std::string replacement = "\xEF\xBF\xBD";
  EXPECT_EQ(xml_escape(std::string("nul\0end", 7)), "nul" + replacement + "end");
  EXPECT_EQ(xml_escape("\x1B[0m"), replacement + "[0m");
  EXPECT_EQ(xml_escape("latin-1 \xE9t\xE9"), "latin-1 " + replacement + "t" + replacement);
  EXPECT_EQ(xml_escape("cut \xE2\x82"), "cut " + replacement + replacement);
  EXPECT_EQ(xml_escape("overlong \xC0\xAF"), "overlong " + replacement + replacement);
  EXPECT_EQ(xml_escape("surrogate \xED\xA0\x80"),
            "surrogate " + replacement + replacement + replacement);
}

}  // namespace
}  // namespace mocap::xmltext
