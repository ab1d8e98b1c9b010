// libFuzzer entry for parse_amc against a fixed small skeleton: no input may crash, hang or
// trip a sanitizer, and any motion that parses must write and parse back to identical data.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_checks.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"

namespace {

// tests/fuzz/seeds/skeleton.asf, which scripts/fuzz.sh also gives the ASF fuzzer as a seed:
// root with 6 dofs, a bone without dofs, and bones with 3, 2 (unusual order) and 1 dofs.
const mocap::motion::AsfSkeleton& skeleton() {
  static const mocap::motion::AsfSkeleton parsed = [] {
    try {
      return mocap::motion::read_asf_file(MOCAP_FUZZ_SKELETON_ASF);
    } catch (const mocap::motion::ParseError& error) {
      std::fprintf(stderr, "the AMC fuzzer's skeleton does not load: %s\n", error.what());
      std::abort();
    }
  }();
  return parsed;
}

void parse_and_round_trip(std::string_view text, const mocap::motion::AmcReadOptions& options) {
  using namespace mocap::motion;
  AmcMotion motion;
  try {
    motion = parse_amc(text, skeleton(), options, "fuzz.amc");
  } catch (const ParseError& error) {
    if (error.message().empty()) mocap::fuzz::round_trip_failure("empty error message");
    return;
  }
  const std::string written = write_amc(motion, skeleton());
  try {
    mocap::fuzz::check_same(motion, parse_amc(written, skeleton(), {}, "rewritten.amc"));
  } catch (const ParseError& error) {
    std::fprintf(stderr, "rewritten motion does not parse: %s\n", error.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  parse_and_round_trip(text, {});
  std::vector<std::string> warnings;
  parse_and_round_trip(text, {mocap::motion::MissingBonePolicy::zero_with_warning, &warnings});
  return 0;
}
