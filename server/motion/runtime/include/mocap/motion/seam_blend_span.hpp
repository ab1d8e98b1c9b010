#pragma once
// The samples around a loop's seam that were cross-faded (loop_seam.hpp builds the blend).

#include <cstddef>

namespace mocap::motion {

struct SeamBlendSpan {
  std::size_t before = 0;  // samples of the blend before the seam (frames before A and B)
  std::size_t after = 0;   // samples after it (frames after A and B)
  std::size_t width() const noexcept { return before + after; }
};

}  // namespace mocap::motion
