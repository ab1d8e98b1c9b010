#pragma once
// One [[osc]] block of the mocapd config: a clip played at a rate and sent as OSC bundles to
// one UDP or TCP target (config/mocapd.reference.toml documents every key, docs/clients.md
// "OSC" the address space).

#include <string>
#include <vector>

namespace mocap::daemon {

struct OscSettings {
  std::string target;              // "HOST:PORT" or "[IPV6]:PORT" (required)
  std::string protocol = "udp";    // "udp" or "tcp"
  std::string clip;                // empty: the first served clip
  std::string mode = "raw";        // "raw", "fit" or "loop"
  double rate_hz = 60.0;           // bundles per second, kMinOscRateHz..kMaxOscRateHz
  double speed = 1.0;              // clip seconds per second, (0, 100]
  bool repeat = true;              // raw/fit: wrap at the clip end; false: hold the last pose
  double start_time = 0.0;         // clip seconds at the first bundle (>= 0)
  std::vector<std::string> bones;  // bone names; empty: every bone (dof_values: with dofs)
  std::string kind = "world_transforms";  // or "dof_values"
  std::string prefix = "mocap";           // first address part(s); empty: none

  // Where the block was declared ("file:line:column"), and the keys checked once the clips are
  // loaded ("file:line:column: osc[N].key", at the block for a key left out).
  std::string origin;
  std::string target_origin, clip_origin, mode_origin, bones_origin;
};

inline constexpr double kMinOscRateHz = 1.0;
inline constexpr double kMaxOscRateHz = 2000.0;

}  // namespace mocap::daemon
