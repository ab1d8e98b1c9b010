#include "rig_tool_common.hpp"

#include <csignal>

#include "mocap/rig/rig_file.hpp"

namespace mocap::rig::tools {

std::atomic<bool> stop_requested{false};

namespace {
void on_stop_signal(int) { stop_requested = true; }
}  // namespace

RigConfig load_rig_for_interface(const std::string& rig_file, const std::string& interface) {
  RigConfig config = load_rig_file(rig_file);
  if (!interface.empty())
    for (auto& [name, transport] : config.transports)
      if (transport.kind == TransportKind::socketcan) transport.interface = interface;
  return config;
}

void install_stop_signals() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace mocap::rig::tools
