#pragma once
// Data and helpers for the multilevel tests: channels of the synthetic walk (synth.hpp).

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/synth.hpp"

namespace mocap::test {

// One channel (bone `bone`, its dof number `dof`) of the synthetic walk at 120 fps.
inline std::vector<double> synthetic_channel(const std::string& bone, std::size_t dof,
                                             double seconds) {
  const motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
  const motion::AmcMotion amc =
      motion::make_synthetic_motion(asf, motion::SynthKind::walk, seconds);
  const int b = asf.find_bone(bone);
  if (b < 0 || dof >= asf.bones[b].dofs.size())
    throw std::logic_error("no channel " + bone + "/" + std::to_string(dof));
  std::vector<double> values(amc.frame_count);
  for (std::size_t f = 0; f < values.size(); ++f)
    values[f] = amc.frame(f)[amc.channel_offset[b] + dof];
  return values;
}

template <class F>
void expect_invalid_argument(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' does not mention '" << needle << "'";
  }
}

}  // namespace mocap::test
