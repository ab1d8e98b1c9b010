#include "uhid_board_sim.hpp"

#include <fcntl.h>
#include <linux/uhid.h>
#include <unistd.h>

#include <poll.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "mocap/rig/codec/hid_report.hpp"
#include "rig_tool_common.hpp"

namespace mocap::rig::tools {

namespace {
std::atomic<int> plug_toggles{0};
void on_plug_signal(int) { ++plug_toggles; }
}  // namespace

std::vector<std::uint8_t> board_report_descriptor(const HidReportLayout& layout) {
  const auto bytes = static_cast<std::uint8_t>(2 * layout.slots);
  std::vector<std::uint8_t> descriptor = {
      0x06, 0x00, 0xFF,  // Usage Page (vendor 0xFF00)
      0x09, 0x01,        // Usage (1)
      0xA1, 0x01,        // Collection (Application)
  };
  if (layout.report_id != 0) descriptor.insert(descriptor.end(), {0x85, layout.report_id});
  descriptor.insert(descriptor.end(), {
                                          0x15, 0x00,         // Logical Minimum (0)
                                          0x26, 0xFF,  0x00,  // Logical Maximum (255)
                                          0x75, 0x08,         // Report Size (8)
                                          0x95, bytes,        // Report Count
                                          0x09, 0x02,         // Usage (2)
                                          0x91, 0x02,         // Output (Data, Var, Abs)
                                          0x95, bytes,        // Report Count
                                          0x09, 0x03,         // Usage (3)
                                          0x81, 0x02,         // Input (Data, Var, Abs)
                                          0xC0,               // End Collection
                                      });
  return descriptor;
}

UhidBoard::UhidBoard(const RigConfig& config, const std::string& transport,
                     UhidBoardOptions options, std::FILE* log)
    : transport_(config.transports.at(transport)), options_(options), log_(log) {
  if (transport_.kind != TransportKind::hid)
    throw std::invalid_argument("transport '" + transport + "' is not an hid transport");
  slot_actuator_.assign(static_cast<std::size_t>(transport_.hid_layout.slots), -1);
  for (const ActuatorConfig& actuator : config.actuators) {
    if (actuator.transport != transport) continue;
    slot_actuator_[static_cast<std::size_t>(actuator.address)] =
        static_cast<int>(actuators_.size());
    const double start = std::clamp(actuator.home_position + options_.start_offset,
                                    actuator.min_position, actuator.max_position);
    servos_.emplace_back(sim::servo_params_for(actuator), start);
    servo_slot_.push_back(static_cast<std::size_t>(actuator.address));
    actuators_.push_back(actuator);
  }
  fd_ = ::open("/dev/uhid", O_RDWR | O_CLOEXEC | O_NONBLOCK);
  if (fd_ < 0)
    throw std::runtime_error(std::string("cannot open /dev/uhid: ") + std::strerror(errno) +
                             " (is the uhid module loaded?)");
}

UhidBoard::~UhidBoard() {
  if (plugged_) unplug();
  if (fd_ >= 0) ::close(fd_);
}

void UhidBoard::write_event(const void* event, std::size_t size, const char* what) {
  if (::write(fd_, event, size) != static_cast<ssize_t>(size))
    throw std::runtime_error(std::string("/dev/uhid: ") + what +
                             " failed: " + std::strerror(errno));
}

void UhidBoard::plug() {
  if (plugged_) return;
  uhid_event event{};
  event.type = UHID_CREATE2;
  std::snprintf(reinterpret_cast<char*>(event.u.create2.name), sizeof event.u.create2.name,
                "mocap HID servo board (%s)", transport_.name.c_str());
  std::snprintf(reinterpret_cast<char*>(event.u.create2.phys), sizeof event.u.create2.phys,
                "mocap-rig-sim/uhid");
  std::snprintf(reinterpret_cast<char*>(event.u.create2.uniq), sizeof event.u.create2.uniq, "%s",
                transport_.serial.c_str());
  const std::vector<std::uint8_t> descriptor = board_report_descriptor(transport_.hid_layout);
  std::memcpy(event.u.create2.rd_data, descriptor.data(), descriptor.size());
  event.u.create2.rd_size = static_cast<std::uint16_t>(descriptor.size());
  event.u.create2.bus = 0x03;  // BUS_USB
  event.u.create2.vendor = transport_.vendor_id;
  event.u.create2.product = transport_.product_id;
  write_event(&event, sizeof event, "create");
  plugged_ = true;
  limp_ = true;
  if (log_ != nullptr) std::fprintf(log_, "plugged %.6f\n", last_advance_s_);
}

void UhidBoard::unplug() {
  if (!plugged_) return;
  uhid_event event{};
  event.type = UHID_DESTROY;
  write_event(&event, sizeof event, "destroy");
  plugged_ = false;
  limp_ = true;
  for (sim::ServoModel& servo : servos_) servo.set_enabled(false);
  if (log_ != nullptr) std::fprintf(log_, "unplugged %.6f\n", last_advance_s_);
}

void UhidBoard::on_output(const std::uint8_t* data, std::size_t size, double now_s) {
  std::vector<std::int32_t> values;
  try {
    values = codec::hid::decode_report(transport_.hid_layout, std::span(data, size));
  } catch (const std::invalid_argument& error) {
    if (log_ != nullptr) std::fprintf(log_, "bad-report %.6f %s\n", now_s, error.what());
    return;
  }
  ++output_reports_;
  last_output_s_ = now_s;
  if (limp_ && log_ != nullptr) std::fprintf(log_, "driving %.6f\n", now_s);
  limp_ = false;
  for (std::size_t i = 0; i < servos_.size(); ++i) {
    servos_[i].set_enabled(true);
    servos_[i].set_target(values[servo_slot_[i]]);
  }
  if (log_ != nullptr) {
    std::fprintf(log_, "out %.6f", now_s);
    for (std::int32_t value : values) std::fprintf(log_, " %d", value);
    std::fprintf(log_, "\n");
  }
}

void UhidBoard::handle_events(double now_s) {
  uhid_event event{};
  while (plugged_) {
    const ssize_t got = ::read(fd_, &event, sizeof event);
    if (got < 0) {
      if (errno == EAGAIN || errno == EINTR) return;
      throw std::runtime_error(std::string("/dev/uhid: read failed: ") + std::strerror(errno));
    }
    switch (event.type) {
      case UHID_OUTPUT:
        if (event.u.output.rtype == UHID_OUTPUT_REPORT)
          on_output(event.u.output.data, std::min<std::size_t>(event.u.output.size, UHID_DATA_MAX),
                    now_s);
        break;
      case UHID_GET_REPORT: {
        // No feature reports: refuse, as a board without them would.
        uhid_event reply{};
        reply.type = UHID_GET_REPORT_REPLY;
        reply.u.get_report_reply.id = event.u.get_report.id;
        reply.u.get_report_reply.err = EIO;
        write_event(&reply, sizeof reply, "get-report reply");
        break;
      }
      case UHID_SET_REPORT: {
        uhid_event reply{};
        reply.type = UHID_SET_REPORT_REPLY;
        reply.u.set_report_reply.id = event.u.set_report.id;
        reply.u.set_report_reply.err = EIO;
        write_event(&reply, sizeof reply, "set-report reply");
        break;
      }
      case UHID_OPEN:
        if (log_ != nullptr) std::fprintf(log_, "opened %.6f\n", now_s);
        break;
      case UHID_CLOSE:
        if (log_ != nullptr) std::fprintf(log_, "closed %.6f\n", now_s);
        break;
      default:
        break;
    }
  }
}

void UhidBoard::advance(double now_s) {
  const double dt = now_s - last_advance_s_;
  last_advance_s_ = now_s;
  if (!limp_ && last_output_s_ >= 0.0 && now_s - last_output_s_ > options_.board_timeout_s) {
    limp_ = true;
    for (sim::ServoModel& servo : servos_) servo.set_enabled(false);
    if (log_ != nullptr) std::fprintf(log_, "timeout %.6f\n", now_s);
  }
  if (dt > 0.0)
    for (sim::ServoModel& servo : servos_) servo.step(dt);
  if (!plugged_ || options_.input_rate_hz <= 0.0 || now_s < next_input_s_) return;
  next_input_s_ = now_s + 1.0 / options_.input_rate_hz;
  std::vector<std::int32_t> values(slot_actuator_.size(), 0);
  for (std::size_t i = 0; i < servos_.size(); ++i)
    values[servo_slot_[i]] = static_cast<std::int32_t>(std::lround(servos_[i].output_position()));
  const std::vector<std::uint8_t> report = codec::hid::encode_report(transport_.hid_layout, values);
  uhid_event event{};
  event.type = UHID_INPUT2;
  // Unnumbered reports travel without the id byte.
  const std::size_t skip = transport_.hid_layout.report_id == 0 ? 1 : 0;
  event.u.input2.size = static_cast<std::uint16_t>(report.size() - skip);
  std::memcpy(event.u.input2.data, report.data() + skip, report.size() - skip);
  write_event(&event, sizeof event, "input");
  ++input_reports_;
}

int run_uhid_board(const std::string& rig_file, std::string transport_name, double duration_s,
                   const std::string& ready_file, const std::string& log_file,
                   const UhidBoardOptions& options) {
  using Clock = std::chrono::steady_clock;
  const RigConfig config = load_rig_for_interface(rig_file, "");
  if (transport_name.empty()) {
    for (const auto& [name, transport] : config.transports)
      if (transport.kind == TransportKind::hid) {
        transport_name = name;
        break;
      }
    if (transport_name.empty()) throw std::invalid_argument(rig_file + ": no hid transport");
  }
  const auto found = config.transports.find(transport_name);
  if (found == config.transports.end() || found->second.kind != TransportKind::hid)
    throw std::invalid_argument(rig_file + ": no hid transport '" + transport_name + "'");
  std::FILE* log = log_file.empty() ? stdout : std::fopen(log_file.c_str(), "w");
  if (log == nullptr) throw std::runtime_error("cannot write the log file " + log_file);
  struct sigaction action {};
  action.sa_handler = on_plug_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGUSR1, &action, nullptr);

  UhidBoard board(config, transport_name, options, log);
  board.plug();
  std::printf("rig-sim: uhid board %04x:%04x for rig '%s' (transport '%s')\n",
              found->second.vendor_id, found->second.product_id, config.name.c_str(),
              transport_name.c_str());
  std::fflush(stdout);
  if (!ready_file.empty()) std::ofstream(ready_file) << "ready\n";
  const Clock::time_point start = Clock::now();
  int toggles_seen = 0;
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  while (!stop_requested) {
    const double now = seconds();
    if (duration_s > 0.0 && now >= duration_s) break;
    for (const int toggles = plug_toggles; toggles_seen < toggles; ++toggles_seen)
      board.plugged() ? board.unplug() : board.plug();
    pollfd descriptor{board.fd(), POLLIN, 0};
    if (::poll(&descriptor, 1, 2) > 0) board.handle_events(seconds());
    board.advance(seconds());
    std::fflush(log);
  }
  std::fprintf(log, "summary output-reports %zu input-reports %zu\n", board.output_reports(),
               board.input_reports());
  if (log != stdout) std::fclose(log);
  return 0;
}

}  // namespace mocap::rig::tools
