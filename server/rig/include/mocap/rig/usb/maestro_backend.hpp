#pragma once
// The `usb` backend: Pololu Maestro servo controllers on their native USB interface, with
// libusb-1.0 vendor control transfers (codec/maestro_usb.hpp). One controller per usb
// transport, found by VID/PID (+ serial). Arming clears errors and sets each channel's own
// speed/acceleration limits from the rig file; disable and e-stop set target 0 (pulses off).
// Positions are read back from the servo status. A transfer that finds the device gone marks
// it lost (fault, motion stops); service() looks for it again periodically.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocap/rig/codec/maestro_usb.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/serviced_backend.hpp"

namespace mocap::rig::usb {

struct MaestroStatistics {
  std::uint64_t transfers = 0;  // control transfers that completed
  std::uint64_t failures = 0;   // transfers that failed (stall, timeout, device gone)
  std::uint64_t reconnects = 0;
};

struct MaestroOptions {
  std::chrono::milliseconds reopen_interval{250};
  unsigned transfer_timeout_ms = 100;
};

// Maestro speed (0.25 µs per 10 ms) and acceleration (0.25 µs per 10 ms per 80 ms) limits at
// or just above an actuator's max_velocity/max_acceleration in µs/s and µs/s², so the device's
// own limiter never slows motion the envelope allows. 0 = no limit (the value would not fit).
std::uint16_t maestro_speed_limit(double max_velocity_us_per_s);
std::uint16_t maestro_acceleration_limit(double max_acceleration_us_per_s2);

class MaestroBackend final : public ServicedBackend {
 public:
  // Throws std::invalid_argument when an actuator is not `maestro` on a usb transport.
  explicit MaestroBackend(RigConfig config, MaestroOptions options = {});
  ~MaestroBackend() override;

  // read_feedback() reads every controller's servo status (one IN transfer each).
  void open() override;
  void close() override;
  void arm() override;
  void disarm() override;
  void send_setpoints(std::span<const ActuatorSetpoint> setpoints) override;
  void estop() override;
  std::vector<ActuatorFeedback> read_feedback() override;

  // Looks for lost controllers when their retry is due, then sleeps out `timeout`.
  void service(std::chrono::milliseconds timeout) override;
  bool connected() const override;
  std::uint64_t reconnects() const override { return statistics_.reconnects; }
  std::string statistics_text() const override;
  MaestroStatistics statistics() const { return statistics_; }

 private:
  struct Device;
  struct Devices;  // detail::DeviceSet<Device>

  bool try_open(Device& device, std::string& why);
  bool transfer(Device& device, const codec::maestro::ControlTransfer& request,
                std::vector<std::uint8_t>* reply = nullptr);
  void stop_pulses();

  RigConfig config_;
  MaestroOptions options_;
  std::unique_ptr<Devices> devices_;
  MaestroStatistics statistics_;
  bool armed_ = false;
};

}  // namespace mocap::rig::usb
