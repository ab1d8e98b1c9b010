#pragma once
// The backend a rig file calls for (sim, socketcan, hid or usb), built by rig::make_backend,
// with its kind, for the rig thread: it services every kind the same way (simulated devices
// advance, SocketCAN waits for frames, HID/USB re-open unplugged devices and read input reports).

#include <cstdint>
#include <memory>
#include <string>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/rig_config.hpp"
#include "rig_settings.hpp"

namespace mocap::daemon {

// "sim", "socketcan", "hid" or "usb": the kind every transport of the rig file names ("sim"
// when settings.backend forces it). Throws std::runtime_error naming the rig file otherwise.
std::string choose_rig_backend(const RigSettings& settings, const rig::RigConfig& config);

class RigBackend {
 public:
  // Throws what rig::make_backend throws (std::invalid_argument), e.g. when `kind` is not
  // built into this mocapd.
  RigBackend(const std::string& kind, const rig::RigConfig& config);
  ~RigBackend();
  RigBackend(const RigBackend&) = delete;
  RigBackend& operator=(const RigBackend&) = delete;

  rig::ActuatorBackend& device() { return *backend_; }
  const std::string& kind() const { return kind_; }

  // Lets the backend's world move on: simulated devices advance by `sim_dt`; the others wait
  // up to `wait_ms` for input, and HID/USB re-open lost devices when their retry is due.
  void service(double sim_dt, int wait_ms);
  // False while a device is lost (unplugged HID board or Maestro); always true otherwise.
  bool connected() const;
  // Successful re-opens after a loss since open().
  std::uint64_t reconnects() const;

 private:
  std::string kind_;
  std::unique_ptr<rig::ActuatorBackend> backend_;
};

}  // namespace mocap::daemon
