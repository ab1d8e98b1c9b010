// libFuzzer entry for parse_bvh: no input may crash, hang or trip a sanitizer, an error always
// says what is wrong, and whatever parses is a skeleton the runtime accepts (what mocapd loads
// it can serve): motion::Skeleton builds from it and its frames have the skeleton's layout.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "fuzz_checks.hpp"
#include "mocap/motion/bvh.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/skeleton.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mocap::motion;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  BvhMotion bvh;
  try {
    bvh = parse_bvh(text, "fuzz.bvh");
  } catch (const ParseError& error) {
    if (error.message().empty()) mocap::fuzz::round_trip_failure("empty error message");
    return 0;
  }
  try {
    const Skeleton skeleton(bvh.skeleton);
    if (skeleton.channel_count() != bvh.motion.channels_per_frame ||
        bvh.motion.values.size() != bvh.motion.frame_count * bvh.motion.channels_per_frame) {
      std::fprintf(stderr, "BVH frames do not have the skeleton's layout\n");
      std::abort();
    }
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "a parsed BVH skeleton is refused by Skeleton: %s\n", error.what());
    std::abort();
  }
  return 0;
}
