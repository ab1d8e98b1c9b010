// format_double and json_quote against the text Python 3 prints for the same values
// (json.dumps / repr), plus a round-trip property over many doubles.

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "mocap/jsontext/json_text.hpp"

namespace {

using mocap::jsontext::format_double;
using mocap::jsontext::json_quote;

TEST(FormatDouble, MatchesPythonRepr) {
  const struct {
    double value;
    const char* python;
  } cases[] = {
      {0.0, "0.0"},
      {-0.0, "-0.0"},
      {1.5, "1.5"},
      {0.1, "0.1"},
      {1e-5, "1e-05"},
      {1e-4, "0.0001"},
      {0.00012, "0.00012"},
      {1e16, "1e+16"},
      {1e15, "1000000000000000.0"},
      {9999999999999998.0, "9999999999999998.0"},
      {123456789.123, "123456789.123"},
      {5e-324, "5e-324"},
      {1.7976931348623157e308, "1.7976931348623157e+308"},
      {0.1 + 0.2, "0.30000000000000004"},
      {-1.2345e-7, "-1.2345e-07"},
      {2.5e-5, "2.5e-05"},
      {100.0, "100.0"},
      {-42.0, "-42.0"},
  };
  for (const auto& c : cases) EXPECT_EQ(format_double(c.value), c.python) << c.python;
}

TEST(FormatDouble, NonFiniteUsesPythonsJsonSpelling) {
  EXPECT_EQ(format_double(std::numeric_limits<double>::quiet_NaN()), "NaN");
  EXPECT_EQ(format_double(std::numeric_limits<double>::infinity()), "Infinity");
  EXPECT_EQ(format_double(-std::numeric_limits<double>::infinity()), "-Infinity");
}

TEST(FormatDouble, RoundTripsEveryFiniteDouble) {
  std::mt19937_64 random(20261214);
  for (int i = 0; i < 20000; ++i) {
    const double value = std::bit_cast<double>(random());
    if (!std::isfinite(value)) continue;
    const std::string text = format_double(value);
    char* end = nullptr;
    const double back = std::strtod(text.c_str(), &end);
    ASSERT_EQ(*end, '\0') << text;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(value)) << text;
  }
}

TEST(JsonQuote, MatchesPythonEnsureAscii) {
  EXPECT_EQ(json_quote("plain"), R"("plain")");
  EXPECT_EQ(json_quote(R"(say "hi")"), R"("say \"hi\"")");
  EXPECT_EQ(json_quote(R"(back\slash)"), R"("back\\slash")");
  EXPECT_EQ(json_quote("\x01\x1f\x7f"), R"("\u0001\u001f\u007f")");
  EXPECT_EQ(json_quote("tab\tnl\nret\r\b\f"), R"("tab\tnl\nret\r\b\f")");
  EXPECT_EQ(json_quote("/"), R"("/")");
  EXPECT_EQ(json_quote(""), R"("")");
  EXPECT_EQ(json_quote(std::string_view("a\0b", 3)), R"("a\u0000b")");
}

TEST(JsonQuote, EscapesUtf8AsUtf16CodeUnits) {
  EXPECT_EQ(json_quote("caf\xc3\xa9"), R"("caf\u00e9")");
  EXPECT_EQ(json_quote("\xe2\x82\xac"), R"("\u20ac")");
  EXPECT_EQ(json_quote("\xf0\x9f\x98\x80"), R"("\ud83d\ude00")");  // U+1F600
}

TEST(JsonQuote, MalformedUtf8BecomesReplacementCharacters) {
  EXPECT_EQ(json_quote("\xff"), R"("\ufffd")");
  EXPECT_EQ(json_quote("\xc0\xaf"), R"("\ufffd\ufffd")");    // overlong lead byte
  EXPECT_EQ(json_quote("\xe2\x41\x42"), R"("\ufffdAB")");    // bad continuation byte
  EXPECT_EQ(json_quote("x\xe2\x82"), R"("x\ufffd\ufffd")");  // truncated at the end
}

}  // namespace
