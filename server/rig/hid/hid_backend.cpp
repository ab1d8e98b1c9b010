#include "mocap/rig/hid/hid_backend.hpp"

#include <hidapi/hidapi.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include "mocap/rig/codec/hid_report.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace mocap::rig::hid {

namespace {

using Clock = std::chrono::steady_clock;

std::string narrow(const wchar_t* text) {
  std::string out;
  if (text == nullptr) return out;
  for (; *text != 0; ++text) out += (*text > 0 && *text < 128) ? static_cast<char>(*text) : '?';
  return out;
}

std::string error_text(hid_device* device) {
  std::string text = narrow(hid_error(device));
  return text.empty() ? "unknown hidapi error" : text;
}

std::string hex4(std::uint16_t value) {
  char text[8];
  std::snprintf(text, sizeof text, "%04x", value);
  return text;
}

// hidapi is initialised once per process, on first use; hid_exit would pull it out from under
// any other backend instance, so it is never called.
void ensure_hidapi() {
  static const int status = hid_init();
  if (status != 0) throw HidError("hidapi initialisation failed: " + error_text(nullptr));
}

}  // namespace

struct HidBackend::Device {
  const TransportConfig* transport = nullptr;
  hid_device* handle = nullptr;
  std::string path;  // last opened hidraw node
  std::vector<std::size_t> actuators;
  std::vector<std::int32_t> slots;  // current slot values; slots no actuator uses stay 0
  bool lost = false;
  Clock::time_point next_retry{};

  std::string describe() const {
    std::string text =
        "HID device " + hex4(transport->vendor_id) + ":" + hex4(transport->product_id);
    if (!transport->serial.empty()) text += " serial '" + transport->serial + "'";
    text += " (transport '" + transport->name + "'";
    if (!path.empty()) text += ", " + path;
    return text + ")";
  }
};

HidBackend::HidBackend(RigConfig config, HidOptions options)
    : config_(std::move(config)), options_(std::move(options)) {
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < config_.actuators.size(); ++i) {
    const ActuatorConfig& actuator = config_.actuators[i];
    const TransportConfig& transport = config_.transport_of(actuator);
    if (actuator.protocol != Protocol::hid || transport.kind != TransportKind::hid)
      throw std::invalid_argument("hid backend: actuator '" + actuator.name +
                                  "' is not an hid actuator on an hid transport");
    auto [found, inserted] = index_of.emplace(transport.name, devices_.size());
    if (inserted) {
      auto device = std::make_unique<Device>();
      device->transport = &config_.transports.at(transport.name);
      device->slots.assign(static_cast<std::size_t>(transport.hid_layout.slots), 0);
      devices_.push_back(std::move(device));
    }
    devices_[found->second]->actuators.push_back(i);
    device_of_.push_back(found->second);
    ActuatorFeedback feedback;
    feedback.actuator = i;
    feedback_.push_back(feedback);
  }
}

HidBackend::~HidBackend() { close(); }

bool HidBackend::try_open(Device& device, std::string& why) {
  const TransportConfig& transport = *device.transport;
  std::string path = options_.path_override;
  if (path.empty()) {
    hid_device_info* list = hid_enumerate(transport.vendor_id, transport.product_id);
    for (hid_device_info* item = list; item != nullptr; item = item->next)
      if (transport.serial.empty() || narrow(item->serial_number) == transport.serial) {
        path = item->path;
        break;
      }
    hid_free_enumeration(list);
    if (path.empty()) {
      why = "not found";
      return false;
    }
  }
  hid_device* handle = hid_open_path(path.c_str());
  if (handle == nullptr) {
    why = "cannot open " + path + ": " + error_text(nullptr);
    return false;
  }
  device.handle = handle;
  device.path = path;
  device.lost = false;
  for (std::size_t actuator : device.actuators) {
    feedback_[actuator].position.reset();
    feedback_[actuator].enabled = false;
  }
  return true;
}

void HidBackend::open() {
  if (open_) return;
  ensure_hidapi();
  for (auto& device : devices_) {
    std::string why;
    if (!try_open(*device, why)) {
      close();
      throw HidError(device->describe() + ": " + why);
    }
  }
  open_ = true;
}

void HidBackend::close() {
  for (auto& device : devices_) {
    if (device->handle != nullptr) hid_close(device->handle);
    device->handle = nullptr;
    device->lost = false;
  }
  open_ = false;
  sending_ = false;
}

void HidBackend::require_open(const char* operation) const {
  if (!open_) throw std::logic_error(std::string("hid backend: ") + operation + " before open()");
}

void HidBackend::lose(Device& device, const std::string& what) {
  ++statistics_.io_failures;
  faults_.push_back({BackendFault::kWholeRig, device.describe() + " lost: " + what});
  if (device.handle != nullptr) hid_close(device.handle);
  device.handle = nullptr;
  device.lost = true;
  device.next_retry = Clock::now() + options_.reopen_interval;
  for (std::size_t actuator : device.actuators) {
    feedback_[actuator].position.reset();
    feedback_[actuator].enabled = false;
  }
}

void HidBackend::arm() {
  require_open("arm");
  sending_ = true;
  for (auto& device : devices_)
    for (std::size_t actuator : device->actuators) feedback_[actuator].enabled = !device->lost;
}

void HidBackend::disarm() {
  sending_ = false;
  for (ActuatorFeedback& item : feedback_) item.enabled = false;
}

void HidBackend::estop() { disarm(); }

void HidBackend::send_setpoints(std::span<const ActuatorSetpoint> setpoints) {
  require_open("send_setpoints");
  if (setpoints.size() != config_.actuators.size())
    throw std::invalid_argument("hid backend: " + std::to_string(setpoints.size()) +
                                " setpoints for " + std::to_string(config_.actuators.size()) +
                                " actuators");
  if (!sending_) return;
  for (auto& device : devices_) {
    if (device->handle == nullptr) continue;
    for (std::size_t actuator : device->actuators) {
      const ActuatorConfig& config = config_.actuators[actuator];
      device->slots[static_cast<std::size_t>(config.address)] =
          counts_position(config, setpoints[actuator].position);
    }
    const std::vector<std::uint8_t> report =
        codec::hid::encode_report(device->transport->hid_layout, device->slots);
    const int written = hid_write(device->handle, report.data(), report.size());
    if (written < 0)
      lose(*device, "write failed: " + error_text(device->handle));
    else
      ++statistics_.reports_sent;
  }
}

void HidBackend::drain(Device& device, int first_timeout_ms) {
  const HidReportLayout& layout = device.transport->hid_layout;
  const std::size_t size = codec::hid::report_size(layout);
  // Unnumbered reports (id 0) arrive without the id byte: read after a leading 0.
  const std::size_t skip = layout.report_id == 0 ? 1 : 0;
  std::vector<std::uint8_t> buffer(size + 1, 0);
  int timeout_ms = first_timeout_ms;
  while (device.handle != nullptr) {
    const int got =
        hid_read_timeout(device.handle, buffer.data() + skip, size + 1 - skip, timeout_ms);
    timeout_ms = 0;
    if (got == 0) return;
    if (got < 0) {
      lose(device, "read failed: " + error_text(device.handle));
      return;
    }
    ++statistics_.reports_received;
    const std::size_t length = static_cast<std::size_t>(got) + skip;
    // Other reports the board may send (other ids, other sizes) carry no positions.
    if (length != size || buffer[0] != layout.report_id) continue;
    const std::vector<std::int32_t> values =
        codec::hid::decode_report(layout, std::span(buffer.data(), size));
    for (std::size_t actuator : device.actuators) {
      const ActuatorConfig& config = config_.actuators[actuator];
      feedback_[actuator].position =
          static_cast<double>(values[static_cast<std::size_t>(config.address)]);
    }
  }
}

std::vector<ActuatorFeedback> HidBackend::read_feedback() {
  require_open("read_feedback");
  for (auto& device : devices_) drain(*device, 0);
  return feedback_;
}

std::vector<BackendFault> HidBackend::poll_faults() {
  std::vector<BackendFault> faults;
  faults.swap(faults_);
  return faults;
}

void HidBackend::service(std::chrono::milliseconds timeout) {
  require_open("service");
  const Clock::time_point now = Clock::now();
  for (auto& device : devices_) {
    if (!device->lost || now < device->next_retry) continue;
    std::string why;
    if (try_open(*device, why))
      ++statistics_.reconnects;
    else
      device->next_retry = now + options_.reopen_interval;
  }
  if (timeout.count() <= 0) return;
  // Wait on the first open device; read_feedback() drains the others.
  for (auto& device : devices_)
    if (device->handle != nullptr) {
      drain(*device, static_cast<int>(timeout.count()));
      return;
    }
  std::this_thread::sleep_for(timeout);
}

bool HidBackend::connected() const {
  return open_ && std::none_of(devices_.begin(), devices_.end(),
                               [](const auto& device) { return device->lost; });
}

std::vector<std::string> HidBackend::device_paths() const {
  std::vector<std::string> paths;
  for (const auto& device : devices_) paths.push_back(device->path);
  return paths;
}

}  // namespace mocap::rig::hid
