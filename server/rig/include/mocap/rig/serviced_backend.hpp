#pragma once
// A backend with its own I/O to run between ticks (SocketCAN sockets, hidraw devices, libusb
// controllers), so a driver loop can pump any of them through one interface.

#include <chrono>

#include "mocap/rig/actuator_backend.hpp"

namespace mocap::rig {

class ServicedBackend : public ActuatorBackend {
 public:
  // Waits up to `timeout` for I/O, then does what is due: receives pending input, retries
  // queued output, re-opens lost devices. Call between ticks.
  virtual void service(std::chrono::milliseconds timeout) = 0;
  // Rig time means nothing to real devices: only the wait counts.
  void between_ticks(double /*dt*/, std::chrono::milliseconds wait) final { service(wait); }
};

}  // namespace mocap::rig
