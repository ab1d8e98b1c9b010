#include "mocap/rig/hid/hid_backend.hpp"

#include <hidapi/hidapi.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include "device_set.hpp"
#include "mocap/rig/codec/hid_report.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace mocap::rig::hid {

namespace {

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
  if (status != 0) throw BackendError("hidapi initialisation failed: " + error_text(nullptr));
}

}  // namespace

struct HidBackend::Device : detail::PluggableDevice {
  hid_device* handle = nullptr;
  std::string path;                 // last opened hidraw node
  std::vector<std::int32_t> slots;  // current slot values; slots no actuator uses stay 0

  std::string describe() const {
    std::string text =
        "HID device " + hex4(transport->vendor_id) + ":" + hex4(transport->product_id);
    if (!transport->serial.empty()) text += " serial '" + transport->serial + "'";
    text += " (transport '" + transport->name + "'";
    if (!path.empty()) text += ", " + path;
    return text + ")";
  }
  void release() {
    if (handle != nullptr) hid_close(handle);
    handle = nullptr;
  }
};

struct HidBackend::Devices : detail::DeviceSet<Device> {
  using DeviceSet::DeviceSet;
};

HidBackend::HidBackend(RigConfig config, HidOptions options)
    : config_(std::move(config)), options_(std::move(options)) {
  devices_ = std::make_unique<Devices>(
      config_, "hid backend", Protocol::hid, TransportKind::hid,
      "an hid actuator on an hid transport", options_.reopen_interval,
      [](Device& device, const TransportConfig& transport) {
        device.slots.assign(static_cast<std::size_t>(transport.hid_layout.slots), 0);
      });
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
  return true;
}

void HidBackend::open() {
  if (devices_->is_open()) return;
  ensure_hidapi();
  devices_->open([this](Device& device, std::string& why) { return try_open(device, why); });
}

void HidBackend::close() {
  devices_->close();
  sending_ = false;
}

void HidBackend::lose(Device& device, const std::string& what) {
  ++statistics_.io_failures;
  report_fault(devices_->lose(device, what));
}

void HidBackend::arm() {
  devices_->require_open("arm");
  sending_ = true;
  devices_->set_enabled(true);
}

void HidBackend::disarm() {
  sending_ = false;
  devices_->set_enabled(false);
}

void HidBackend::estop() { disarm(); }

void HidBackend::send_setpoints(std::span<const ActuatorSetpoint> setpoints) {
  devices_->require_open("send_setpoints");
  devices_->require_setpoints(setpoints.size());
  if (!sending_) return;
  for (auto& device : devices_->devices()) {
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
  std::vector<ActuatorFeedback>& feedback = devices_->feedback();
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
      feedback[actuator].position =
          static_cast<double>(values[static_cast<std::size_t>(config.address)]);
    }
  }
}

std::vector<ActuatorFeedback> HidBackend::read_feedback() {
  devices_->require_open("read_feedback");
  for (auto& device : devices_->devices()) drain(*device, 0);
  return devices_->feedback();
}

void HidBackend::service(std::chrono::milliseconds timeout) {
  devices_->require_open("service");
  statistics_.reconnects += devices_->retry_lost(
      [this](Device& device, std::string& why) { return try_open(device, why); });
  if (timeout.count() <= 0) return;
  // Wait on the first open device; read_feedback() drains the others.
  for (auto& device : devices_->devices())
    if (device->handle != nullptr) {
      drain(*device, static_cast<int>(timeout.count()));
      return;
    }
  std::this_thread::sleep_for(timeout);
}

bool HidBackend::connected() const { return devices_->connected(); }

std::string HidBackend::statistics_text() const {
  return "reports sent " + std::to_string(statistics_.reports_sent) + ", received " +
         std::to_string(statistics_.reports_received) + ", io failures " +
         std::to_string(statistics_.io_failures) + ", reconnects " +
         std::to_string(statistics_.reconnects);
}

std::vector<std::string> HidBackend::device_paths() const {
  std::vector<std::string> paths;
  for (const auto& device : devices_->devices()) paths.push_back(device->path);
  return paths;
}

}  // namespace mocap::rig::hid
