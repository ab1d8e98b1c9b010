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

// Root with 6 dofs, a bone without dofs, and bones with 3, 2 (unusual order) and 1 dofs.
constexpr std::string_view kSkeletonText = R"(:version 1.10
:name fuzz
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lhipjoint
     direction 0.6 -0.7 0.3
     length 2.5
     axis 0 0 0 XYZ
  end
  begin
     id 2
     name lfemur
     direction 0.34 -0.94 0
     length 7.1
     axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 3
     name lfoot
     direction 0.17 -0.48 0.86
     length 2.9
     axis -90 0 20 XYZ
    dof rz rx
    limits (-70.0 20.0)
           (-45.0 90.0)
  end
  begin
     id 4
     name ltoes
     direction 0 0 1
     length 1.4
     axis -90 0 20 XYZ
    dof rx
    limits (-inf inf)
  end
:hierarchy
  begin
    root lhipjoint
    lhipjoint lfemur
    lfemur lfoot
    lfoot ltoes
  end
)";

const mocap::motion::AsfSkeleton& skeleton() {
  static const mocap::motion::AsfSkeleton parsed = mocap::motion::parse_asf(kSkeletonText);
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
