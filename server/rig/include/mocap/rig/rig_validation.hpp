#pragma once
// Cross-field checks of a RigConfig: run by the rig file parser, and usable on configs built
// in code. Single-field checks (types, finiteness, min < max, home in limits) happen while
// parsing, and are repeated here so a hand-built config cannot skip them.

#include <optional>
#include <string>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig {

struct RigProblem {
  int actuator_index = -1;  // -1: not about one actuator
  std::string key;          // key inside the actuator (or a top-level path)
  std::string message;
};

std::optional<RigProblem> find_rig_problem(const RigConfig& config);

// Throws std::invalid_argument describing the first problem.
void validate_rig(const RigConfig& config);

}  // namespace mocap::rig
