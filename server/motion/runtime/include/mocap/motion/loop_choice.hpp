#pragma once
// Which loop a clip gets (the loop part of a clip's build record, clip.hpp; mocapd's `loop` key).

#include <cstddef>
#include <cstdint>

namespace mocap::motion {

// None, the best window found, or a window of 0-based frames A:B.
struct LoopChoice {
  enum class Kind : std::uint8_t { off, automatic, window };
  Kind kind = Kind::off;
  std::size_t start_frame = 0;  // window only
  std::size_t end_frame = 0;
};

}  // namespace mocap::motion
