#include "rig_backend.hpp"

#include <chrono>
#include <stdexcept>

#include <fmt/format.h>

#include "mocap/rig/serviced_backend.hpp"

#if MOCAP_RIG_HAS_SIM
#include "mocap/rig/sim/sim_backend.hpp"
#endif
#if MOCAP_RIG_HAS_SOCKETCAN
#include "mocap/rig/socketcan/socketcan_backend.hpp"
#endif
#if MOCAP_RIG_HAS_HID
#include "mocap/rig/hid/hid_backend.hpp"
#endif
#if MOCAP_RIG_HAS_USB
#include "mocap/rig/usb/maestro_backend.hpp"
#endif

namespace mocap::daemon {

std::string choose_rig_backend(const RigSettings& settings, const rig::RigConfig& config) {
  if (settings.backend == "sim") return "sim";
  bool all_sim = true, all_can = true, all_hid = true, all_usb = true;
  for (const auto& [name, transport] : config.transports) {
    all_sim &= transport.kind == rig::TransportKind::sim;
    all_can &= transport.kind == rig::TransportKind::socketcan;
    all_hid &= transport.kind == rig::TransportKind::hid;
    all_usb &= transport.kind == rig::TransportKind::usb;
  }
  if (all_sim) return "sim";
  if (all_can) return "socketcan";
  if (all_hid) return "hid";
  if (all_usb) return "usb";
  throw std::runtime_error(fmt::format(
      "rig file {}: mocapd drives one backend per rig: every transport sim, socketcan, hid or "
      "usb (or any rig with rig.backend = \"sim\")",
      settings.file.string()));
}

RigBackend::RigBackend(const std::string& kind, const rig::RigConfig& config) : kind_(kind) {
#if MOCAP_RIG_HAS_SIM
  if (kind == "sim") backend_ = std::make_unique<rig::sim::SimBackend>(config);
#endif
#if MOCAP_RIG_HAS_SOCKETCAN
  if (kind == "socketcan") backend_ = std::make_unique<rig::socketcan::SocketCanBackend>(config);
#endif
#if MOCAP_RIG_HAS_HID
  if (kind == "hid") backend_ = std::make_unique<rig::hid::HidBackend>(config);
#endif
#if MOCAP_RIG_HAS_USB
  if (kind == "usb") backend_ = std::make_unique<rig::usb::MaestroBackend>(config);
#endif
  if (!backend_)
    throw std::runtime_error(
        fmt::format("rig backend \"{}\" is not built into this mocapd (CMake option)", kind));
  serviced_ = dynamic_cast<rig::ServicedBackend*>(backend_.get());
}

RigBackend::~RigBackend() = default;

void RigBackend::service(double sim_dt, int wait_ms) {
#if MOCAP_RIG_HAS_SIM
  if (auto* sim = dynamic_cast<rig::sim::SimBackend*>(backend_.get())) sim->advance(sim_dt);
#endif
  if (serviced_) serviced_->service(std::chrono::milliseconds(wait_ms));
  (void)sim_dt;
}

bool RigBackend::connected() const { return !serviced_ || serviced_->connected(); }

std::uint64_t RigBackend::reconnects() const { return serviced_ ? serviced_->reconnects() : 0; }

}  // namespace mocap::daemon
