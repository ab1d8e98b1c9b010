#pragma once
// A backend with its own I/O to run between ticks (SocketCAN sockets, hidraw devices, libusb
// controllers), so a driver loop can pump any of them through one interface.

#include <chrono>
#include <cstdint>

#include "mocap/rig/actuator_backend.hpp"

namespace mocap::rig {

class ServicedBackend : public ActuatorBackend {
 public:
  // Waits up to `timeout` for I/O, then does what is due: receives pending input, retries
  // queued output, re-opens lost devices. Call between ticks.
  virtual void service(std::chrono::milliseconds timeout) = 0;
  // Every device is open (false while one is lost). A bus has no device to lose: true.
  virtual bool connected() const { return true; }
  // Successful re-opens of a lost device since open(); a bus never re-opens: 0.
  virtual std::uint64_t reconnects() const { return 0; }
};

}  // namespace mocap::rig
