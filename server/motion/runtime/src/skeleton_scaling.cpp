#include <cmath>
#include <stdexcept>
#include <string>

#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

AsfSkeleton scale_bone_lengths(const AsfSkeleton& skeleton,
                               std::span<const BoneLengthScale> scales) {
  AsfSkeleton scaled = skeleton;
  for (const BoneLengthScale& scale : scales) {
    if (!std::isfinite(scale.factor) || scale.factor < 0.0)
      throw std::invalid_argument("scale_bone_lengths: factor for bone '" + scale.bone +
                                  "' must be finite and >= 0, got " + std::to_string(scale.factor));
    int index = -1;
    for (std::size_t candidate = 0; candidate < scaled.bones.size(); ++candidate)
      if (scaled.bones[candidate].name == scale.bone) index = static_cast<int>(candidate);
    if (index < 0)
      throw std::invalid_argument("scale_bone_lengths: skeleton '" + skeleton.name +
                                  "' has no bone named '" + scale.bone + "'");
    if (index == 0)
      throw std::invalid_argument("scale_bone_lengths: the root ('" + scale.bone +
                                  "') has no length to scale");
    scaled.bones[static_cast<std::size_t>(index)].length *= scale.factor;
  }
  return scaled;
}

}  // namespace mocap::motion
