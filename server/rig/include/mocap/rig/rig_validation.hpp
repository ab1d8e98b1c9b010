#pragma once
// Cross-field checks of a RigConfig: run by the rig file parser, and usable on configs built
// in code. Single-field checks (types, finiteness, min < max, home in limits) happen while
// parsing, and are repeated here so a hand-built config cannot skip them.

#include <optional>
#include <string>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig {

// The rates and periods a rig is held to (docs/rig-safety.md, "Rates and periods"). The rig
// thread sleeps one period between ticks, so the slowest rate bounds how long an e-stop or a
// shutdown waits; the fastest keeps a tick within what the host and a CAN bus can carry.
inline constexpr double kMinUpdateRateHz = 10.0;
inline constexpr double kMaxUpdateRateHz = 2000.0;
// watchdog_periods / update_rate_hz: a watchdog slower than this no longer guards a moving rig.
inline constexpr double kMaxWatchdogTimeout_s = 10.0;
// actuators[].sim.time_constant_s of the simulated servos.
inline constexpr double kMaxSimTimeConstant_s = 10.0;

struct RigProblem {
  int actuator_index = -1;  // -1: not about one actuator
  std::string key;          // key inside the actuator (or a top-level path)
  std::string message;
};

std::optional<RigProblem> find_rig_problem(const RigConfig& config);

// Throws std::invalid_argument describing the first problem.
void validate_rig(const RigConfig& config);

}  // namespace mocap::rig
