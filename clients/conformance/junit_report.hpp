#pragma once
// The JUnit XML report of a conformance run (`mocap-conformance --junit FILE`), the format CI
// systems read to show each case: one <testsuite> holding a <testcase> per case that ran, with
// its time and a <failure> or <skipped> child carrying the reason.

#include <string>
#include <string_view>
#include <vector>

namespace mocap::conformance {

enum class Outcome { passed, failed, skipped };

struct CaseResult {
  std::string name;
  Outcome outcome = Outcome::passed;
  std::string message;  // why it failed or skipped; empty for a pass
  double seconds = 0.0;
};

struct RunReport {
  std::string server;     // the address the suite ran against
  std::string timestamp;  // start of the run, ISO 8601 UTC ("2026-01-31T12:00:00Z")
  double seconds = 0.0;   // the whole run
  std::vector<CaseResult> cases;
};

std::string junit_xml(const RunReport& report);

// The current time as RunReport::timestamp spells it.
std::string utc_timestamp_now();

}  // namespace mocap::conformance
