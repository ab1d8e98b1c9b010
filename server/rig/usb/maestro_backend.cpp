#include "mocap/rig/usb/maestro_backend.hpp"

#include <libusb-1.0/libusb.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include "device_set.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace mocap::rig::usb {

namespace {

namespace maestro = codec::maestro;

std::string hex4(std::uint16_t value) {
  char text[8];
  std::snprintf(text, sizeof text, "%04x", value);
  return text;
}

std::string usb_error(int code) { return libusb_error_name(code); }

// The device is gone (unplugged, reset, or its gadget unbound): look for it again.
bool means_lost(int code) { return code == LIBUSB_ERROR_NO_DEVICE || code == LIBUSB_ERROR_IO; }

}  // namespace

std::uint16_t maestro_speed_limit(double max_velocity_us_per_s) {
  const double units = std::ceil(max_velocity_us_per_s * 4.0 / 100.0);
  return units >= 1.0 && units <= 65535.0 ? static_cast<std::uint16_t>(units) : 0;
}

std::uint16_t maestro_acceleration_limit(double max_acceleration_us_per_s2) {
  const double units = std::ceil(max_acceleration_us_per_s2 * 4.0 / 100.0 / 12.5);
  return units >= 1.0 && units <= 255.0 ? static_cast<std::uint16_t>(units) : 0;
}

struct MaestroBackend::Device : detail::PluggableDevice {
  // A context per device, made afresh for every open: without a udev daemon libusb's device
  // list never learns of a replugged device, a new context scans the bus again.
  libusb_context* context = nullptr;
  libusb_device_handle* handle = nullptr;
  maestro::StateRead state_read;

  std::string describe() const {
    std::string text = "Maestro " + hex4(transport->vendor_id) + ":" + hex4(transport->product_id);
    if (!transport->serial.empty()) text += " serial '" + transport->serial + "'";
    return text + " (transport '" + transport->name + "')";
  }
  void release() {
    if (handle != nullptr) libusb_close(handle);
    if (context != nullptr) libusb_exit(context);
    handle = nullptr;
    context = nullptr;
  }
};

struct MaestroBackend::Devices : detail::DeviceSet<Device> {
  using DeviceSet::DeviceSet;
};

MaestroBackend::MaestroBackend(RigConfig config, MaestroOptions options)
    : config_(std::move(config)), options_(options) {
  devices_ =
      std::make_unique<Devices>(config_, "usb backend", Protocol::maestro, TransportKind::usb,
                                "a maestro actuator on a usb transport", options_.reopen_interval,
                                [](Device& device, const TransportConfig& transport) {
                                  device.state_read = maestro::get_state(transport.product_id);
                                });
}

MaestroBackend::~MaestroBackend() { close(); }

bool MaestroBackend::try_open(Device& device, std::string& why) {
  device.release();
  const TransportConfig& transport = *device.transport;
  if (int status = libusb_init(&device.context); status != 0) {
    device.context = nullptr;
    why = "libusb_init failed: " + usb_error(status);
    return false;
  }
  libusb_device** list = nullptr;
  const ssize_t count = libusb_get_device_list(device.context, &list);
  why = "not found";
  for (ssize_t i = 0; i < count && device.handle == nullptr; ++i) {
    libusb_device_descriptor descriptor{};
    if (libusb_get_device_descriptor(list[i], &descriptor) != 0 ||
        descriptor.idVendor != transport.vendor_id || descriptor.idProduct != transport.product_id)
      continue;
    libusb_device_handle* handle = nullptr;
    if (int status = libusb_open(list[i], &handle); status != 0) {
      why = "cannot open: " + usb_error(status);
      continue;
    }
    if (!transport.serial.empty()) {
      unsigned char serial[128] = {};
      const int length = descriptor.iSerialNumber == 0
                             ? -1
                             : libusb_get_string_descriptor_ascii(handle, descriptor.iSerialNumber,
                                                                  serial, sizeof serial - 1);
      if (length < 0 || transport.serial != reinterpret_cast<const char*>(serial)) {
        libusb_close(handle);
        continue;
      }
    }
    device.handle = handle;
  }
  if (list != nullptr) libusb_free_device_list(list, 1);
  if (device.handle == nullptr) {
    device.release();
    return false;
  }
  return true;
}

void MaestroBackend::open() {
  devices_->open([this](Device& device, std::string& why) { return try_open(device, why); });
}

void MaestroBackend::close() {
  devices_->close();
  armed_ = false;
}

bool MaestroBackend::transfer(Device& device, const maestro::ControlTransfer& request,
                              std::vector<std::uint8_t>* reply) {
  if (device.handle == nullptr) return false;
  std::vector<std::uint8_t> buffer(request.length);
  const int status = libusb_control_transfer(device.handle, request.request_type, request.request,
                                             request.value, request.index, buffer.data(),
                                             request.length, options_.transfer_timeout_ms);
  if (status < 0) {
    ++statistics_.failures;
    char what[96];
    std::snprintf(what, sizeof what,
                  "request 0x%02x (value %u, index %u) failed: ", request.request, request.value,
                  request.index);
    report_fault(means_lost(status) ? devices_->lose(device, what + usb_error(status))
                                    : devices_->fault(device, what + usb_error(status)));
    return false;
  }
  ++statistics_.transfers;
  if (reply != nullptr) {
    buffer.resize(static_cast<std::size_t>(status));
    *reply = std::move(buffer);
  }
  return true;
}

void MaestroBackend::arm() {
  devices_->require_open("arm");
  std::vector<ActuatorFeedback>& feedback = devices_->feedback();
  for (auto& device : devices_->devices()) {
    if (!transfer(*device, maestro::clear_errors())) continue;
    for (std::size_t actuator : device->actuators) {
      const ActuatorConfig& config = config_.actuators[actuator];
      transfer(*device,
               maestro::set_speed(config.address, maestro_speed_limit(config.max_velocity)));
      transfer(*device, maestro::set_acceleration(
                            config.address, maestro_acceleration_limit(config.max_acceleration)));
      if (device->handle != nullptr) feedback[actuator].enabled = true;
    }
  }
  armed_ = true;
}

void MaestroBackend::stop_pulses() {
  for (auto& device : devices_->devices())
    for (std::size_t actuator : device->actuators)
      transfer(*device, maestro::set_target(config_.actuators[actuator].address, 0));
  devices_->set_enabled(false);
}

void MaestroBackend::disarm() {
  if (!devices_->is_open()) return;
  armed_ = false;
  stop_pulses();
}

void MaestroBackend::estop() {
  devices_->require_open("estop");
  armed_ = false;
  stop_pulses();
}

void MaestroBackend::send_setpoints(std::span<const ActuatorSetpoint> setpoints) {
  devices_->require_open("send_setpoints");
  devices_->require_setpoints(setpoints.size());
  if (!armed_) return;
  for (std::size_t i = 0; i < setpoints.size(); ++i) {
    Device& device = devices_->device_of(i);
    if (device.handle == nullptr) continue;
    transfer(device, encode_maestro_setpoint(config_.actuators[i], setpoints[i]));
  }
}

std::vector<ActuatorFeedback> MaestroBackend::read_feedback() {
  devices_->require_open("read_feedback");
  std::vector<ActuatorFeedback>& feedback = devices_->feedback();
  for (auto& device : devices_->devices()) {
    std::vector<std::uint8_t> reply;
    if (!transfer(*device, device->state_read.transfer, &reply)) continue;
    std::vector<maestro::ServoStatus> servos;
    try {
      servos = maestro::decode_state(device->state_read, reply);
    } catch (const std::invalid_argument& error) {
      report_fault(devices_->fault(*device, error.what()));
      continue;
    }
    for (std::size_t actuator : device->actuators) {
      const maestro::ServoStatus& servo =
          servos[static_cast<std::size_t>(config_.actuators[actuator].address)];
      // Position 0 means the channel sends no pulses: the servo's position is unknown.
      if (servo.position == 0)
        feedback[actuator].position.reset();
      else
        feedback[actuator].position = servo.position / 4.0;
    }
  }
  return feedback;
}

void MaestroBackend::service(std::chrono::milliseconds timeout) {
  devices_->require_open("service");
  statistics_.reconnects += devices_->retry_lost(
      [this](Device& device, std::string& why) { return try_open(device, why); });
  if (timeout.count() > 0) std::this_thread::sleep_for(timeout);
}

bool MaestroBackend::connected() const { return devices_->connected(); }

std::string MaestroBackend::statistics_text() const {
  return "control transfers " + std::to_string(statistics_.transfers) + ", failed " +
         std::to_string(statistics_.failures) + ", reconnects " +
         std::to_string(statistics_.reconnects);
}

}  // namespace mocap::rig::usb
