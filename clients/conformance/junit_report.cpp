#include "junit_report.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>

namespace mocap::conformance {

namespace {

constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD in UTF-8

// Length of the well-formed UTF-8 sequence at the start of `text`, 0 when it is malformed
// (overlong forms, surrogates and code points above U+10FFFF included).
std::size_t utf8_sequence_length(std::string_view text) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const unsigned char lead = byte(0);
  std::size_t length = 0;
  std::uint32_t code = 0;
  if (lead < 0x80) return 1;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
    code = lead & 0x1Fu;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    code = lead & 0x0Fu;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    code = lead & 0x07u;
  } else {
    return 0;
  }
  if (text.size() < length) return 0;
  for (std::size_t i = 1; i < length; ++i) {
    if ((byte(i) & 0xC0u) != 0x80u) return 0;
    code = (code << 6) | (byte(i) & 0x3Fu);
  }
  const bool overlong = (length == 3 && code < 0x800) || (length == 4 && code < 0x10000);
  const bool surrogate = code >= 0xD800 && code <= 0xDFFF;
  if (overlong || surrogate || code > 0x10FFFF) return 0;
  return length;
}

std::string seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", seconds < 0.0 ? 0.0 : seconds);
  return text;
}

std::size_t count(const RunReport& report, Outcome outcome) {
  std::size_t n = 0;
  for (const CaseResult& result : report.cases) n += result.outcome == outcome ? 1 : 0;
  return n;
}

}  // namespace

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x80) {
      const std::size_t length = utf8_sequence_length(text.substr(i));
      out += length == 0 ? kReplacement : text.substr(i, length);
      i += length == 0 ? 1 : length;
      continue;
    }
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      case '\t':
        out += "&#9;";
        break;  // kept as characters even inside attribute values
      case '\n':
        out += "&#10;";
        break;
      case '\r':
        out += "&#13;";
        break;
      default:
        out += byte < 0x20 || byte == 0x7F ? std::string(kReplacement) : std::string(1, c);
    }
    ++i;
  }
  return out;
}

std::string junit_xml(const RunReport& report) {
  const std::string tests = std::to_string(report.cases.size());
  const std::string failures = std::to_string(count(report, Outcome::failed));
  const std::string skipped = std::to_string(count(report, Outcome::skipped));
  const std::string time = seconds_text(report.seconds);
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<testsuites name=\"mocap-conformance\" tests=\"" + tests + "\" failures=\"" + failures +
         "\" errors=\"0\" skipped=\"" + skipped + "\" time=\"" + time + "\">\n";
  out += "  <testsuite name=\"mocap-conformance\" tests=\"" + tests + "\" failures=\"" + failures +
         "\" errors=\"0\" skipped=\"" + skipped + "\" time=\"" + time + "\" timestamp=\"" +
         xml_escape(report.timestamp) + "\">\n";
  out += "    <properties>\n      <property name=\"server\" value=\"" + xml_escape(report.server) +
         "\"/>\n    </properties>\n";
  for (const CaseResult& result : report.cases) {
    out += "    <testcase name=\"" + xml_escape(result.name) +
           "\" classname=\"mocap-conformance\" time=\"" + seconds_text(result.seconds) + "\"";
    const std::string message = xml_escape(result.message);
    switch (result.outcome) {
      case Outcome::passed:
        out += "/>\n";
        break;
      case Outcome::failed:
        out += ">\n      <failure message=\"" + message + "\" type=\"failure\">" + message +
               "</failure>\n    </testcase>\n";
        break;
      case Outcome::skipped:
        out += ">\n      <skipped message=\"" + message + "\"/>\n    </testcase>\n";
        break;
    }
  }
  out += "  </testsuite>\n</testsuites>\n";
  return out;
}

std::string utc_timestamp_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

}  // namespace mocap::conformance
