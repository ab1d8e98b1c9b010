#pragma once
// What the pluggable-device backends (hid, usb) share: one device per transport serving some
// actuators, opened together, lost on an I/O failure (fault, feedback cleared, motion on it
// stops) and re-opened by service() once its retry is due. The backend supplies the device
// type (derived from PluggableDevice, with describe() and release()) and how to open one.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::detail {

struct PluggableDevice {
  const TransportConfig* transport = nullptr;
  std::vector<std::size_t> actuators;  // indices into RigConfig::actuators
  bool lost = false;
  std::chrono::steady_clock::time_point next_retry{};
};

template <typename Device>
class DeviceSet {
 public:
  using Clock = std::chrono::steady_clock;

  // `backend`: the name errors start with ("hid backend: ..."). Throws std::invalid_argument
  // for an actuator that is not `protocol` on a `kind` transport (`what` names both).
  // `init(Device&, const TransportConfig&)` runs once per new device.
  template <typename Init>
  DeviceSet(const RigConfig& config, std::string backend, Protocol protocol, TransportKind kind,
            const char* what, std::chrono::milliseconds reopen_interval, Init init)
      : backend_(std::move(backend)), reopen_interval_(reopen_interval) {
    std::map<std::string, std::size_t> index_of;
    for (std::size_t i = 0; i < config.actuators.size(); ++i) {
      const ActuatorConfig& actuator = config.actuators[i];
      const TransportConfig& transport = config.transport_of(actuator);
      if (actuator.protocol != protocol || transport.kind != kind)
        throw std::invalid_argument(backend_ + ": actuator '" + actuator.name + "' is not " + what);
      auto [found, inserted] = index_of.emplace(transport.name, devices_.size());
      if (inserted) {
        auto device = std::make_unique<Device>();
        device->transport = &config.transports.at(transport.name);
        init(*device, transport);
        devices_.push_back(std::move(device));
      }
      devices_[found->second]->actuators.push_back(i);
      device_of_.push_back(found->second);
      ActuatorFeedback item;
      item.actuator = i;
      feedback_.push_back(item);
    }
  }

  // Opens every device with `try_open(Device&, std::string& why) -> bool`; on the first that
  // fails closes them all and throws BackendError naming it.
  template <typename TryOpen>
  void open(TryOpen try_open) {
    if (open_) return;
    for (auto& device : devices_) {
      std::string why;
      if (!try_open(*device, why)) {
        close();
        throw BackendError(device->describe() + ": " + why);
      }
      opened(*device);
    }
    open_ = true;
  }

  void close() {
    for (auto& device : devices_) {
      device->release();
      device->lost = false;
    }
    open_ = false;
  }

  bool is_open() const { return open_; }
  void require_open(const char* operation) const {
    if (!open_) throw std::logic_error(backend_ + ": " + operation + " before open()");
  }
  void require_setpoints(std::size_t count) const {
    if (count != feedback_.size())
      throw std::invalid_argument(backend_ + ": " + std::to_string(count) + " setpoints for " +
                                  std::to_string(feedback_.size()) + " actuators");
  }

  // The device went away: close it, retry after the reopen interval. Returns the fault for
  // the backend to report.
  [[nodiscard]] BackendFault lose(Device& device, const std::string& what) {
    BackendFault fault{BackendFault::kWholeRig, device.describe() + " lost: " + what};
    device.release();
    device.lost = true;
    device.next_retry = Clock::now() + reopen_interval_;
    clear_feedback(device);
    return fault;
  }
  // A failure on a device that stays open, as a fault naming it.
  [[nodiscard]] BackendFault fault(const Device& device, const std::string& what) const {
    return {BackendFault::kWholeRig, device.describe() + ": " + what};
  }

  // Re-opens lost devices whose retry is due; returns how many came back.
  template <typename TryOpen>
  std::uint64_t retry_lost(TryOpen try_open) {
    std::uint64_t back = 0;
    const Clock::time_point now = Clock::now();
    for (auto& device : devices_) {
      if (!device->lost || now < device->next_retry) continue;
      std::string why;
      if (try_open(*device, why)) {
        opened(*device);
        ++back;
      } else {
        device->next_retry = now + reopen_interval_;
      }
    }
    return back;
  }

  bool connected() const {
    return open_ && std::none_of(devices_.begin(), devices_.end(),
                                 [](const auto& device) { return device->lost; });
  }
  // Feedback `enabled` follows whether the device is there.
  void set_enabled(bool enabled) {
    for (auto& device : devices_)
      for (std::size_t actuator : device->actuators)
        feedback_[actuator].enabled = enabled && !device->lost;
  }

  std::vector<std::unique_ptr<Device>>& devices() { return devices_; }
  const std::vector<std::unique_ptr<Device>>& devices() const { return devices_; }
  Device& device_of(std::size_t actuator) { return *devices_[device_of_[actuator]]; }
  std::vector<ActuatorFeedback>& feedback() { return feedback_; }

 private:
  void opened(Device& device) {
    device.lost = false;
    clear_feedback(device);
  }
  void clear_feedback(const Device& device) {
    for (std::size_t actuator : device.actuators) {
      feedback_[actuator].position.reset();
      feedback_[actuator].enabled = false;
    }
  }

  std::string backend_;
  std::chrono::milliseconds reopen_interval_;
  std::vector<std::unique_ptr<Device>> devices_;
  std::vector<std::size_t> device_of_;  // per actuator: index into devices_
  std::vector<ActuatorFeedback> feedback_;
  bool open_ = false;
};

}  // namespace mocap::rig::detail
