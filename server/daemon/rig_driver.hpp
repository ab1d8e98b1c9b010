#pragma once
// Drives a servo rig from a clip playback: a dedicated thread ticks at the rig's update rate
// on rig::CyclicTimer (absolute clock_nanosleep deadlines), evaluates the playback pose with the
// server's LayoutSampler, maps channels to actuators, passes them through the SafetyEnvelope and
// sends them through the backend. RIG_CONTROL commands are queued to that thread; status is a
// snapshot any thread may read. See docs/server.md ("Driving a rig").

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clip_store.hpp"
#include "mocap/protocol/messages.hpp"
#include "rig_command_log.hpp"
#include "rig_settings.hpp"

namespace mocap::daemon {

struct RigActuatorStatus {
  std::string name;
  double commanded = 0.0;        // last commanded position (actuator units)
  double target = 0.0;           // the envelope's current target
  std::optional<double> actual;  // device-reported position, when the device reports one
  std::optional<double> error;   // commanded - actual
};

struct RigStatusSnapshot {
  std::string rig_name;
  std::string backend;  // "sim", "socketcan", "hid" or "usb"
  double rate_hz = 0.0;
  protocol::RigState state = protocol::RigState::disarmed;
  std::string envelope_state;  // SafetyEnvelope state name
  std::uint32_t faults = 0;    // envelope fault bits latched since the last arm
  std::uint64_t backend_faults = 0;
  std::string last_fault;  // newest backend fault text
  bool connected = true;   // every device present (false while an HID/USB device is unplugged)
  std::uint64_t device_losses = 0;  // unplugs seen; each one disarms the rig
  std::uint64_t reconnects = 0;     // re-opens after an unplug
  bool playing = false;
  std::string clip, mode;
  double speed = 1.0;
  bool loop = true;
  double playback_time = 0.0;  // clip seconds
  std::uint64_t ticks = 0;
  std::uint64_t missed_periods = 0;
  // Deviation of each tick's period from the nominal one, over the last 16384 ticks.
  double jitter_p50_us = 0.0, jitter_p99_us = 0.0, jitter_max_us = 0.0;
  std::vector<RigActuatorStatus> actuators;
  // The client deadman (docs/rig-safety.md, "When the controlling client goes away").
  std::uint64_t controller = 0;    // session whose arm or start was accepted last; 0: none
  std::string on_client_lost;      // "stop", "hold" or "continue"
  std::uint64_t clients_lost = 0;  // times the controlling session ended while the rig moved
  std::string last_client_lost;    // what was done the last time
  RigCommandLogStatus command_log;
};

// Answer to one RIG_CONTROL command: the state after it, or an error for ERROR.
struct RigCommandResult {
  protocol::RigState state = protocol::RigState::disarmed;
  std::optional<protocol::ErrorCode> error;
  std::string text;
};

// What RIG_PLAYBACK selects: the rig follows `clip` in `mode` ("raw", "fit" or "loop") at
// `speed` clip seconds per second, wrapping at the clip end when `loop` (mode loop never ends).
struct RigPlaybackChoice {
  std::string clip;
  std::string mode = "raw";
  double speed = 1.0;
  bool loop = true;
};

class RigDriver {
 public:
  // Loads and checks the rig file against the playback clip (every mapped channel must exist).
  // Throws std::runtime_error naming the rig file, the actuator or the channel.
  RigDriver(const RigSettings& settings, const ClipStore& clips);
  ~RigDriver();
  RigDriver(const RigDriver&) = delete;
  RigDriver& operator=(const RigDriver&) = delete;

  // Opens the backend (throws naming the interface) and starts the rig thread.
  void start();
  // Disarms, stops the thread and closes the backend. Idempotent.
  void stop();

  // Latches the e-stop; the next tick sends the devices' stop command. Thread-safe, lock-free.
  void estop() noexcept;

  // Runs `command` on the rig thread; `done` is called there with the result. `session` is the
  // server's id of the session that sent it (0: none, e.g. armed_on_start): an accepted arm or
  // start makes that session the rig's controller (see session_ended).
  using Done = std::function<void(RigCommandResult)>;
  void command(protocol::RigCommand command, double seek_time, std::uint64_t session, Done done);

  // Builds the playback on the calling thread (a bad choice is answered at once, the text
  // naming the RIG_PLAYBACK field), then swaps it in on the rig thread, from time 0; refused
  // while the rig is playing. `done` may run on either thread.
  void select(const RigPlaybackChoice& choice, std::uint64_t session, Done done);

  // The client deadman: a session ended (disconnect or close). If it controls the rig while
  // the rig moves, the next tick applies `[rig] on_client_lost` (stop, hold or continue).
  // Thread-safe; does nothing once the rig is stopped.
  void session_ended(std::uint64_t session);

  RigStatusSnapshot status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocap::daemon
