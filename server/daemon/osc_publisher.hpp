#pragma once
// OSC output: every [[osc]] block (osc_settings.hpp) is one OscOutput with a thread of its own
// ("mocapd-osc-N") that ticks on absolute steady-clock deadlines at the block's rate, samples
// its clip through the server's LayoutSampler at the tick's clip time and sends one OSC bundle,
// timestamped with the wall-clock time the pose is for, to a UDP or TCP target. The bundle is
// laid out once with liblo; a tick only writes the timetag and the floats into it and hands it
// to a non-blocking socket, so ticks never allocate and never wait on the network (and never on
// the I/O thread). docs/server.md "OSC output", docs/clients.md "OSC".

#include <memory>
#include <vector>

#include "clip_store.hpp"
#include "osc_settings.hpp"
#include "server_stats.hpp"

namespace mocap::daemon {

class OscOutput;

class OscPublishers {
 public:
  // Builds every output against the clips being served: the clip, its mode, the bone names,
  // the addresses, the bundle size and the target (name lookup; a UDP target is connected, so
  // an unreachable network shows here). Throws ConfigError located at the block's key.
  OscPublishers(const std::vector<OscSettings>& settings, const ClipStore& clips,
                ServerStats& stats);
  ~OscPublishers();
  OscPublishers(const OscPublishers&) = delete;
  OscPublishers& operator=(const OscPublishers&) = delete;

  void start();  // one thread per output; the first bundle goes at once
  void stop();   // stops and joins every thread; idempotent

 private:
  std::vector<std::unique_ptr<OscOutput>> outputs_;
};

}  // namespace mocap::daemon
