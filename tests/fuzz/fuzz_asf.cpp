// libFuzzer entry for parse_asf: no input may crash, hang or trip a sanitizer, and any
// skeleton that parses must write and parse back to identical data.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_checks.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mocap::motion;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  AsfSkeleton skeleton;
  try {
    skeleton = parse_asf(text, "fuzz.asf");
  } catch (const ParseError& error) {
    if (error.message().empty()) mocap::fuzz::round_trip_failure("empty error message");
    return 0;
  }
  const std::string written = write_asf(skeleton);
  try {
    mocap::fuzz::check_same(skeleton, parse_asf(written, "rewritten.asf"));
  } catch (const ParseError& error) {
    std::fprintf(stderr, "rewritten skeleton does not parse: %s\n", error.what());
    std::abort();
  }
  return 0;
}
