// mocap-vm-maestro-gadget: the device side of a Pololu Maestro, as a USB gadget function
// (FunctionFS) behind dummy_hcd, so the usb backend drives it through libusb and the real
// kernel USB stack. Answers the vendor control requests the Maestro's native interface has:
// 0x83 get variables (Micro Maestro) / 0x87 servo status (Mini Maestro), 0x84 speed and
// acceleration, 0x85 set target, 0x86 clear errors; models each channel moving towards its
// target at its speed limit; logs every request for mocap-vm-usb-check. FunctionFS hands it
// device-recipient requests because it asks for FUNCTIONFS_ALL_CTRL_RECIP.

#include <endian.h>
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/functionfs.h>
#include <poll.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "mocap/rig/codec/maestro_usb.hpp"

namespace {

namespace maestro = mocap::rig::codec::maestro;
using Clock = std::chrono::steady_clock;

std::atomic<bool> stop{false};
void on_stop(int) { stop = true; }

struct __attribute__((packed)) Descriptors {
  usb_functionfs_descs_head_v2 header;
  __le32 fs_count, hs_count;
  struct __attribute__((packed)) {
    usb_interface_descriptor interface;
    usb_endpoint_descriptor_no_audio endpoint;
  } fs, hs;
};

struct __attribute__((packed)) Strings {
  usb_functionfs_strings_head header;
  __le16 language;
  char text[sizeof "Maestro servo controller (FunctionFS stand-in)"];
};

// One vendor-class interface; its bulk IN endpoint is never used (FunctionFS wants one).
Descriptors make_descriptors() {
  Descriptors d{};
  d.header.magic = htole32(FUNCTIONFS_DESCRIPTORS_MAGIC_V2);
  d.header.length = htole32(sizeof d);
  d.header.flags =
      htole32(FUNCTIONFS_HAS_FS_DESC | FUNCTIONFS_HAS_HS_DESC | FUNCTIONFS_ALL_CTRL_RECIP);
  d.fs_count = d.hs_count = htole32(2);
  for (auto* speed : {&d.fs, &d.hs}) {
    speed->interface = {};
    speed->interface.bLength = USB_DT_INTERFACE_SIZE;
    speed->interface.bDescriptorType = USB_DT_INTERFACE;
    speed->interface.bNumEndpoints = 1;
    speed->interface.bInterfaceClass = USB_CLASS_VENDOR_SPEC;
    speed->interface.iInterface = 1;
    speed->endpoint = {};
    speed->endpoint.bLength = USB_DT_ENDPOINT_SIZE;
    speed->endpoint.bDescriptorType = USB_DT_ENDPOINT;
    speed->endpoint.bEndpointAddress = 1 | USB_DIR_IN;
    speed->endpoint.bmAttributes = USB_ENDPOINT_XFER_BULK;
  }
  d.fs.endpoint.wMaxPacketSize = htole16(64);
  d.hs.endpoint.wMaxPacketSize = htole16(512);
  return d;
}

struct Channel {
  double position = 0.0;  // quarter-microseconds
  std::uint16_t target = 0;
  std::uint16_t speed = 0;
  std::uint8_t acceleration = 0;
};

class Gadget {
 public:
  Gadget(std::uint16_t product_id, double start_us, std::FILE* log)
      : state_read_(maestro::get_state(product_id)), log_(log), start_(Clock::now()) {
    channels_.resize(static_cast<std::size_t>(state_read_.channels));
    for (Channel& channel : channels_) channel.position = start_us * 4.0;
  }

  double now() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  // Channels move towards their targets at their speed limit (0.25 us per 10 ms; 0 = at once).
  void advance() {
    const double t = now(), dt = t - last_;
    last_ = t;
    for (Channel& channel : channels_) {
      if (channel.target == 0) continue;
      const double error = channel.target - channel.position;
      const double step = channel.speed == 0 ? std::abs(error) : channel.speed * dt / 0.01;
      channel.position += std::clamp(error, -step, step);
    }
  }

  // Returns the IN reply, or false to stall the request.
  bool setup(const usb_ctrlrequest& request, std::vector<std::uint8_t>& reply) {
    const std::uint16_t value = le16toh(request.wValue), index = le16toh(request.wIndex);
    const bool in = (request.bRequestType & USB_DIR_IN) != 0;
    if ((request.bRequestType & USB_TYPE_MASK) != USB_TYPE_VENDOR) return false;
    const std::size_t channel = index & 0x7F;
    switch (request.bRequest) {
      case static_cast<std::uint8_t>(maestro::Request::set_target):
        if (in || channel >= channels_.size()) return false;
        channels_[channel].target = value;
        std::fprintf(log_, "target %.6f %zu %u\n", now(), channel, value);
        return true;
      case static_cast<std::uint8_t>(maestro::Request::set_servo_variable):
        if (in || channel >= channels_.size()) return false;
        if (index & 0x80) {
          channels_[channel].acceleration = static_cast<std::uint8_t>(std::min<int>(value, 255));
          std::fprintf(log_, "acceleration %.6f %zu %u\n", now(), channel, value);
        } else {
          channels_[channel].speed = value;
          std::fprintf(log_, "speed %.6f %zu %u\n", now(), channel, value);
        }
        return true;
      case static_cast<std::uint8_t>(maestro::Request::clear_errors):
        if (in) return false;
        std::fprintf(log_, "clear-errors %.6f\n", now());
        return true;
      case static_cast<std::uint8_t>(maestro::Request::get_variables):
      case static_cast<std::uint8_t>(maestro::Request::get_servo_settings): {
        if (!in || request.bRequest != state_read_.transfer.request) return false;
        std::vector<maestro::ServoStatus> servos;
        for (const Channel& servo : channels_)
          servos.push_back({static_cast<std::uint16_t>(std::lround(servo.position)), servo.target,
                            servo.speed, servo.acceleration});
        reply = maestro::encode_state(state_read_, servos);
        reply.resize(std::min<std::size_t>(reply.size(), le16toh(request.wLength)));
        ++state_reads_;
        return true;
      }
      default:
        return false;
    }
  }

  std::size_t state_reads() const { return state_reads_; }

 private:
  maestro::StateRead state_read_;
  std::FILE* log_;
  Clock::time_point start_;
  double last_ = 0.0;
  std::vector<Channel> channels_;
  std::size_t state_reads_ = 0;
};

const char* event_name(int type) {
  switch (type) {
    case FUNCTIONFS_BIND:
      return "bind";
    case FUNCTIONFS_UNBIND:
      return "unbind";
    case FUNCTIONFS_ENABLE:
      return "enable";
    case FUNCTIONFS_DISABLE:
      return "disable";
    case FUNCTIONFS_SUSPEND:
      return "suspend";
    case FUNCTIONFS_RESUME:
      return "resume";
    default:
      return "event";
  }
}

int run(const std::string& ffs_dir, std::uint16_t product_id, double start_us,
        const std::string& log_file, const std::string& ready_file) {
  std::FILE* log = std::fopen(log_file.c_str(), "w");
  if (log == nullptr) throw std::runtime_error("cannot write " + log_file);
  const std::string ep0_path = ffs_dir + "/ep0";
  const int ep0 = ::open(ep0_path.c_str(), O_RDWR);
  if (ep0 < 0) throw std::runtime_error("cannot open " + ep0_path + ": " + std::strerror(errno));
  const Descriptors descriptors = make_descriptors();
  if (::write(ep0, &descriptors, sizeof descriptors) != sizeof descriptors)
    throw std::runtime_error("FunctionFS refused the descriptors: " +
                             std::string(std::strerror(errno)));
  Strings strings{};
  strings.header.magic = htole32(FUNCTIONFS_STRINGS_MAGIC);
  strings.header.length = htole32(sizeof strings);
  strings.header.str_count = htole32(1);
  strings.header.lang_count = htole32(1);
  strings.language = htole16(0x0409);
  std::memcpy(strings.text, "Maestro servo controller (FunctionFS stand-in)", sizeof strings.text);
  if (::write(ep0, &strings, sizeof strings) != sizeof strings)
    throw std::runtime_error("FunctionFS refused the strings: " +
                             std::string(std::strerror(errno)));
  if (!ready_file.empty()) std::ofstream(ready_file) << "ready\n";
  std::printf("maestro-gadget: product %04x on %s\n", product_id, ffs_dir.c_str());
  std::fflush(stdout);

  Gadget gadget(product_id, start_us, log);
  while (!stop) {
    gadget.advance();
    pollfd descriptor{ep0, POLLIN, 0};
    if (::poll(&descriptor, 1, 5) <= 0) continue;
    usb_functionfs_event events[4];
    const ssize_t got = ::read(ep0, events, sizeof events);
    if (got < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      // An unplug in the middle of a control transfer cancels its setup: FunctionFS says so
      // once, with EIDRM, on the next read. The function stays and is bound again on replug.
      if (errno == EIDRM) {
        std::fprintf(log, "setup-cancelled %.6f\n", gadget.now());
        std::fflush(log);
        continue;
      }
      throw std::runtime_error("reading ep0: " + std::string(std::strerror(errno)));
    }
    for (ssize_t i = 0; i < got / static_cast<ssize_t>(sizeof events[0]); ++i) {
      const usb_functionfs_event& event = events[i];
      if (event.type != FUNCTIONFS_SETUP) {
        std::fprintf(log, "%s %.6f\n", event_name(event.type), gadget.now());
        std::fflush(log);
        continue;
      }
      gadget.advance();
      std::vector<std::uint8_t> reply;
      const bool in = (event.u.setup.bRequestType & USB_DIR_IN) != 0;
      const std::uint16_t length = le16toh(event.u.setup.wLength);
      if (gadget.setup(event.u.setup, reply)) {
        // IN: the data stage is our write; OUT: reading (the data, or nothing) acks it.
        if (in) {
          if (::write(ep0, reply.data(), reply.size()) < 0)
            std::fprintf(log, "reply-failed %.6f %s\n", gadget.now(), std::strerror(errno));
        } else {
          std::vector<std::uint8_t> data(length);
          if (::read(ep0, data.data(), data.size()) < 0)
            std::fprintf(log, "ack-failed %.6f %s\n", gadget.now(), std::strerror(errno));
        }
      } else {
        // Stall: a transfer in the wrong direction on ep0.
        std::fprintf(log, "stall %.6f 0x%02x 0x%02x\n", gadget.now(), event.u.setup.bRequestType,
                     event.u.setup.bRequest);
        if (in) {
          [[maybe_unused]] ssize_t ignored = ::read(ep0, nullptr, 0);
        } else {
          [[maybe_unused]] ssize_t ignored = ::write(ep0, nullptr, 0);
        }
      }
      std::fflush(log);
    }
  }
  std::fprintf(log, "summary state-reads %zu\n", gadget.state_reads());
  std::fclose(log);
  ::close(ep0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Plays a Pololu Maestro's native USB interface as a FunctionFS gadget function"};
  std::string ffs_dir, log_file, ready_file;
  int product_id = mocap::rig::codec::kMiniMaestro12;
  double start_us = 1500.0;
  app.add_option("--ffs", ffs_dir, "Mounted FunctionFS instance")->required();
  app.add_option("--product-id", product_id, "Maestro product id (decides the state layout)");
  app.add_option("--start-us", start_us, "Every channel's position at start (us)");
  app.add_option("--log", log_file, "Request log")->required();
  app.add_option("--ready-file", ready_file, "Written once the descriptors are accepted");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  try {
    return run(ffs_dir, static_cast<std::uint16_t>(product_id), start_us, log_file, ready_file);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mocap-vm-maestro-gadget: %s\n", error.what());
    return 1;
  }
}
