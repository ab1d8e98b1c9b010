#include "rig_backend.hpp"

#include <chrono>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "mocap/rig/backends.hpp"

namespace mocap::daemon {

std::string choose_rig_backend(const RigSettings& settings, const rig::RigConfig& config) {
  if (settings.backend == "sim") return "sim";
  std::set<rig::TransportKind> kinds;
  for (const auto& [name, transport] : config.transports) kinds.insert(transport.kind);
  if (kinds.empty()) return "sim";
  // The backend kinds are named as the transport kinds they drive.
  if (kinds.size() == 1) return rig::to_string(*kinds.begin());
  throw std::runtime_error(fmt::format(
      "rig file {}: mocapd drives one backend per rig: every transport sim, socketcan, hid or "
      "usb (or any rig with rig.backend = \"sim\")",
      settings.file.string()));
}

RigBackend::RigBackend(const std::string& kind, const rig::RigConfig& config)
    : kind_(kind), backend_(rig::make_backend(kind, config)) {}

RigBackend::~RigBackend() = default;

void RigBackend::service(double sim_dt, int wait_ms) {
  backend_->between_ticks(sim_dt, std::chrono::milliseconds(wait_ms));
}

bool RigBackend::connected() const { return backend_->connected(); }

std::uint64_t RigBackend::reconnects() const { return backend_->reconnects(); }

}  // namespace mocap::daemon
