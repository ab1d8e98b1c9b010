#pragma once
// Closing a cycle window A..B by cross-fading the recorded motion around B into the recorded
// motion around A (used by build_loop_clip; docs/looping.md).
//
// A signal q is sampled at offsets -before .. n + after from frame A (n = B - A), so q[n + k]
// is frame B + k and q[k] is frame A + k. Around the seam the loop plays
//   L(k) = (1 - beta(k)) q[n + k] + beta(k) q[k],   k in [-before, after],
// beta the quintic smoothstep from 0 at k = -before to 1 at k = after: before the seam it
// follows the frames leading up to B and fades into the frames leading up to A, after it the
// frames following B faded into those following A. The cycle samples are L(k) at index n + k
// (k <= 0) and k (k >= 0), the recorded samples elsewhere; they close exactly (index 0 and n
// both hold L(0)) and, because L is one smooth function of k, a periodic fit through them has
// no kink at the seam. No derivative is estimated, so noise is not amplified.
//
// Deviation from the recording at cycle index i is weight(i) * m(k) with m(k) = q[n + k] - q[k]
// the mismatch between the B side and the A side at that point: weight = 1 - beta(k) after
// the seam (i = k), beta(k) before it (i = n + k), 0 outside the blend.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/motion/seam_blend_span.hpp"

namespace mocap::motion {

// beta at offset k from the seam (k in [-before, after]; clamped outside).
double seam_blend_beta(double k, SeamBlendSpan span) noexcept;

// Weight of the mismatch in the deviation at cycle index i in [0, n] (see above); 0 outside
// the blend. For i in the blend after the seam the mismatch offset is k = i, before it
// k = i - n (see seam_blend_offset).
double seam_blend_deviation_weight(std::size_t i, std::size_t n, SeamBlendSpan span) noexcept;
// Offset k of cycle index i: i for i <= after, i - n for i >= n - before, else 0.
long seam_blend_offset(std::size_t i, std::size_t n, SeamBlendSpan span) noexcept;

// The n + 1 cycle samples from `extended` (n + 1 + span.width() samples: offsets -before ..
// n + after). Throws std::invalid_argument when the sizes disagree, n < 2, the blend covers
// more than the cycle (before + after > n) or a value is not finite.
std::vector<double> crossfade_seam(std::span<const double> extended, std::size_t n,
                                   SeamBlendSpan span);

// The blend for a window A..B of a clip of `frames` frames: up to `wanted` samples on each
// side, taken from the other side where the clip ends (so the blend keeps its width 2 *
// wanted when it can), at most two thirds of the cycle n.
SeamBlendSpan choose_seam_blend(std::size_t start_frame, std::size_t end_frame, std::size_t frames,
                                std::size_t wanted) noexcept;

}  // namespace mocap::motion
