#pragma once
// The `hid` backend: USB-HID servo boards through hidapi (hidraw backend). One device per hid
// transport, opened by path, or by VID/PID (+ serial). Each tick writes one output report
// (report id byte first, then one sample per slot, layout from the rig file); input reports
// with the same layout are read as device positions. A failed write or read marks the device
// lost: motion on it stops, a fault is raised, and service() re-opens it periodically.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/serviced_backend.hpp"

namespace mocap::rig::hid {

struct HidStatistics {
  std::uint64_t reports_sent = 0;
  std::uint64_t reports_received = 0;
  std::uint64_t io_failures = 0;  // writes/reads that failed (each one loses the device)
  std::uint64_t reconnects = 0;   // successful re-opens after a loss
};

struct HidOptions {
  // Opens this hidraw node (e.g. /dev/hidraw0) for every hid transport instead of looking the
  // device up by VID/PID/serial.
  std::string path_override;
  std::chrono::milliseconds reopen_interval{200};
};

class HidBackend final : public ServicedBackend {
 public:
  // Throws std::invalid_argument when an actuator is not `hid` on an hid transport.
  explicit HidBackend(RigConfig config, HidOptions options = {});
  ~HidBackend() override;

  // The boards have no enable command: arming lets reports through, disarm/e-stop stop them
  // (the board's own timeout then acts; see docs/adapters/hid.md). read_feedback() drains
  // pending input reports: an actuator's position is nullopt until its device sent one since
  // it was last opened.
  void open() override;
  void close() override;
  void arm() override;
  void disarm() override;
  void send_setpoints(std::span<const ActuatorSetpoint> setpoints) override;
  void estop() override;
  std::vector<ActuatorFeedback> read_feedback() override;

  // Waits up to `timeout` for input reports and re-opens lost devices when their retry is due.
  void service(std::chrono::milliseconds timeout) override;
  bool connected() const override;
  std::uint64_t reconnects() const override { return statistics_.reconnects; }
  std::string statistics_text() const override;
  HidStatistics statistics() const { return statistics_; }
  // The hidraw path each transport's device was last opened on, in transport order.
  std::vector<std::string> device_paths() const;

 private:
  struct Device;
  struct Devices;  // detail::DeviceSet<Device>

  bool try_open(Device& device, std::string& why);
  void lose(Device& device, const std::string& what);
  void drain(Device& device, int first_timeout_ms);

  RigConfig config_;
  HidOptions options_;
  std::unique_ptr<Devices> devices_;
  HidStatistics statistics_;
  bool sending_ = false;
};

}  // namespace mocap::rig::hid
