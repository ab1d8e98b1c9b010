#include "junit_report.hpp"

#include <mocap/xmltext/xml_text.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>

namespace mocap::conformance {

using xmltext::xml_escape;

namespace {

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
