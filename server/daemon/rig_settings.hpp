#pragma once
// The [rig] section of the mocapd config: which rig file to drive, on which backend, and the
// playback the rig follows (config/mocapd.reference.toml documents every key).

#include <filesystem>
#include <string>

namespace mocap::daemon {

struct RigSettings {
  std::filesystem::path file;  // rig file (TOML); relative paths: against the config's folder
  std::string interface;       // replaces every socketcan transport's interface when not empty
  // "auto": the backend the rig file's transports name (sim, socketcan, hid or usb); "sim": every
  // actuator is simulated in-process, speaking its own protocol.
  std::string backend = "auto";
  std::string clip;          // empty: the first served clip
  std::string mode = "raw";  // "raw", "fit" or "loop" (never ends; `loop` does not apply)
  double speed = 1.0;        // clip seconds per second, > 0
  bool loop = true;          // wrap at the clip end; false: poses stop there (watchdog)
  double start_time = 0.0;   // clip seconds the playback starts at
  bool armed_on_start = false;
  bool play_on_start = false;            // start the playback once armed (with armed_on_start)
  std::string estop_signal = "SIGUSR1";  // "SIGUSR1", "SIGUSR2" or "none"
  std::filesystem::path command_log;     // every tick's command (for bus checks); empty: none
  int command_log_flush_ms = 100;        // longest time a logged line waits for its write
  int realtime_priority = 10;            // SCHED_FIFO priority of the rig thread; 0: normal
  // The client deadman: what the rig does when the session that armed or started it ends
  // while it moves. "stop": no more poses, the watchdog brings it to rest and disables it;
  // "hold": the playback pauses, the rig stays armed holding its pose; "continue": nothing.
  std::string on_client_lost = "stop";
};

}  // namespace mocap::daemon
