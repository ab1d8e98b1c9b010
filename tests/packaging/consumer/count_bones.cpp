// A program outside the mocapd tree that evaluates motion itself with the installed static
// mocap::motion (no server): prints the bone count of the synthetic skeleton the demo clip uses.
#include <cstdio>

#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

int main() {
  const auto skeleton = mocap::motion::Skeleton::build(mocap::motion::make_synthetic_skeleton());
  std::printf("bones %zu\n", skeleton.bone_count());
  return 0;
}
