// mocap-rig-sim: answers on a CAN interface like the ODrive / MIT actuators of a rig file, so
// the SocketCAN backend can be exercised on vcan without hardware; with --uhid, plays the rig's
// HID servo board as a uhid device instead (uhid_board_sim.hpp).

#include <poll.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "can_device_sim.hpp"
#include "mocap/rig/socketcan/can_socket.hpp"
#include "rig_tool_common.hpp"
#include "uhid_board_sim.hpp"

namespace {

using namespace mocap::rig;
using Clock = std::chrono::steady_clock;

int run(const std::string& rig_file, const std::string& interface, std::string transport_name,
        double duration_s, const std::string& ready_file, bool quiet) {
  const RigConfig config = tools::load_rig_for_interface(rig_file, interface);
  if (transport_name.empty()) {
    for (const auto& [name, transport] : config.transports)
      if (transport.kind == TransportKind::socketcan) {
        transport_name = name;
        break;
      }
    if (transport_name.empty()) throw std::invalid_argument(rig_file + ": no socketcan transport");
  }
  const auto found = config.transports.find(transport_name);
  if (found == config.transports.end() || found->second.kind != TransportKind::socketcan)
    throw std::invalid_argument(rig_file + ": no socketcan transport '" + transport_name + "'");

  tools::CanDeviceSim devices(config, transport_name);
  socketcan::CanSocket socket(found->second.interface);
  std::printf("rig-sim: %zu device(s) of rig '%s' on %s\n", devices.device_count(),
              config.name.c_str(), socket.interface().c_str());
  std::fflush(stdout);
  if (!ready_file.empty()) std::ofstream(ready_file) << "ready\n";

  std::uint64_t received = 0, sent = 0, dropped = 0;
  auto send_all = [&](const std::vector<codec::CanFrame>& frames) {
    for (const codec::CanFrame& frame : frames) {
      // A device that cannot transmit just misses that reply, as on a real bus.
      if (socket.send(frame) == socketcan::SendStatus::sent)
        ++sent;
      else
        ++dropped;
    }
  };
  const Clock::time_point start = Clock::now();
  Clock::time_point last = start;
  while (!tools::stop_requested) {
    const Clock::time_point now = Clock::now();
    if (duration_s > 0.0 && std::chrono::duration<double>(now - start).count() >= duration_s) break;
    send_all(devices.advance(std::chrono::duration<double>(now - last).count()));
    last = now;
    pollfd descriptor{socket.fd(), POLLIN, 0};
    if (::poll(&descriptor, 1, 1) > 0) {
      while (auto frame = socket.receive()) {
        if (frame->kind != socketcan::ReceivedFrame::Kind::data) continue;
        ++received;
        send_all(devices.receive(frame->frame));
      }
    }
    if (!quiet)
      for (const std::string& text : devices.take_events())
        std::printf("rig-sim: %.3f %s\n",
                    std::chrono::duration<double>(Clock::now() - start).count(), text.c_str());
    std::fflush(stdout);
  }
  std::printf("rig-sim: received %llu, sent %llu, dropped %llu frames\n",
              static_cast<unsigned long long>(received), static_cast<unsigned long long>(sent),
              static_cast<unsigned long long>(dropped));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Simulates the ODrive/MIT actuators of a rig file on a CAN interface, or (--uhid) its HID "
      "servo board as a uhid device"};
  std::string rig_file, interface, transport, ready_file, log_file;
  double duration_s = 0.0;
  bool quiet = false, uhid = false;
  tools::UhidBoardOptions board;
  app.add_option("--rig", rig_file, "Rig file (TOML)")->required()->check(CLI::ExistingFile);
  app.add_option("--interface", interface, "CAN interface to use instead of the rig file's");
  app.add_option("--transport", transport,
                 "Rig transport to simulate (default: the first CAN one)");
  app.add_option("--duration", duration_s, "Seconds to run (0: until SIGINT/SIGTERM)");
  app.add_option("--ready-file", ready_file, "File written once the socket is bound");
  app.add_flag("--quiet", quiet, "Do not print device events");
  app.add_flag("--uhid", uhid,
               "Play the rig's HID board through /dev/uhid (SIGUSR1 unplugs/replugs it)");
  app.add_option("--log", log_file, "uhid: write decoded reports and events here (default stdout)");
  app.add_option("--input-rate", board.input_rate_hz, "uhid: input reports per second (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--board-timeout", board.board_timeout_s,
                 "uhid: servos go limp after this many seconds without a report")
      ->check(CLI::PositiveNumber);
  app.add_option("--start-offset", board.start_offset,
                 "uhid: servos start this far from home (actuator units)");
  CLI11_PARSE(app, argc, argv);
  tools::install_stop_signals();
  try {
    if (uhid)
      return tools::run_uhid_board(rig_file, transport, duration_s, ready_file, log_file, board);
    return run(rig_file, interface, transport, duration_s, ready_file, quiet);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mocap-rig-sim: %s\n", error.what());
    return 1;
  }
}
