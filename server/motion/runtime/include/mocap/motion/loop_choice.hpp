#pragma once
// Which loop a clip gets (the loop part of a clip's build record, clip.hpp; mocapd's `loop` key).

#include <cstddef>
#include <cstdint>

namespace mocap::motion {

// None, the best window holding the clip's action (automatic, loop_action.hpp), the best
// window of all (automatic_any, which may be an idle stance), or a window of 0-based frames A:B.
struct LoopChoice {
  enum class Kind : std::uint8_t { off, automatic, window, automatic_any };
  Kind kind = Kind::off;
  std::size_t start_frame = 0;  // window only
  std::size_t end_frame = 0;
};

}  // namespace mocap::motion
