#pragma once
// The fitted-clip artefact, format version 1: everything a FittedClip needs except the
// skeleton, as bytes (layout in docs/splines.md). FitReport::bytes is the size of this.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

inline constexpr std::uint16_t kFittedClipFormatVersion = 1;

// Size encode_fitted_clip gives for these channels (no encoding needed).
std::size_t encoded_fitted_clip_size(const QuantizedChannels& channels) noexcept;

std::vector<std::uint8_t> encode_fitted_clip(const FittedClip& clip);

// Throws std::invalid_argument naming the byte offset and what is wrong: bad magic, another
// version, truncation, trailing bytes, a channel count that does not match `skeleton`, or bad
// channel descriptors. The returned clip's report carries the counts and sizes (no errors:
// those are known only to the fit).
FittedClip decode_fitted_clip(const Skeleton& skeleton, std::span<const std::uint8_t> bytes);

}  // namespace mocap::motion
