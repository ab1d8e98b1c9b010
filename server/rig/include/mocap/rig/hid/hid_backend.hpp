#pragma once
// The `hid` backend: USB-HID servo boards through hidapi (hidraw backend). One device per hid
// transport, opened by path, or by VID/PID (+ serial). Each tick writes one output report
// (report id byte first, then one sample per slot, layout from the rig file); input reports
// with the same layout are read as device positions. A failed write or read marks the device
// lost: motion on it stops, a fault is raised, and service() re-opens it periodically.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/serviced_backend.hpp"

namespace mocap::rig::hid {

class HidError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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
  HidBackend(const HidBackend&) = delete;
  HidBackend& operator=(const HidBackend&) = delete;

  // Opens every device; throws HidError naming the device when one cannot be found or opened.
  void open() override;
  void close() override;
  // The boards have no enable command: arming lets reports through, disarm/e-stop stop them
  // (the board's own timeout then acts; see docs/adapters/hid.md).
  void arm() override;
  void disarm() override;
  void send_setpoints(std::span<const ActuatorSetpoint> setpoints) override;
  void estop() override;
  // Drains pending input reports and returns the latest position of every actuator (nullopt
  // until its device sent an input report since it was last opened).
  std::vector<ActuatorFeedback> read_feedback() override;
  std::vector<BackendFault> poll_faults() override;

  // Waits up to `timeout` for input reports and re-opens lost devices when their retry is due.
  void service(std::chrono::milliseconds timeout) override;
  // Every device is open (false while one is lost).
  bool connected() const override;
  std::uint64_t reconnects() const override { return statistics_.reconnects; }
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
