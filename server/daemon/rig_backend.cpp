#include "rig_backend.hpp"

#include <chrono>
#include <stdexcept>

#include <fmt/format.h>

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
}

RigBackend::~RigBackend() = default;

void RigBackend::service(double sim_dt, int wait_ms) {
  const std::chrono::milliseconds wait(wait_ms);
#if MOCAP_RIG_HAS_SIM
  if (auto* sim = dynamic_cast<rig::sim::SimBackend*>(backend_.get())) sim->advance(sim_dt);
#endif
#if MOCAP_RIG_HAS_SOCKETCAN
  if (auto* can = dynamic_cast<rig::socketcan::SocketCanBackend*>(backend_.get()))
    can->service(wait);
#endif
#if MOCAP_RIG_HAS_HID
  if (auto* hid = dynamic_cast<rig::hid::HidBackend*>(backend_.get())) hid->service(wait);
#endif
#if MOCAP_RIG_HAS_USB
  if (auto* usb = dynamic_cast<rig::usb::MaestroBackend*>(backend_.get())) usb->service(wait);
#endif
  (void)sim_dt;
  (void)wait;
}

bool RigBackend::connected() const {
#if MOCAP_RIG_HAS_HID
  if (auto* hid = dynamic_cast<const rig::hid::HidBackend*>(backend_.get()))
    return hid->connected();
#endif
#if MOCAP_RIG_HAS_USB
  if (auto* usb = dynamic_cast<const rig::usb::MaestroBackend*>(backend_.get()))
    return usb->connected();
#endif
  return true;
}

std::uint64_t RigBackend::reconnects() const {
#if MOCAP_RIG_HAS_HID
  if (auto* hid = dynamic_cast<const rig::hid::HidBackend*>(backend_.get()))
    return hid->statistics().reconnects;
#endif
#if MOCAP_RIG_HAS_USB
  if (auto* usb = dynamic_cast<const rig::usb::MaestroBackend*>(backend_.get()))
    return usb->statistics().reconnects;
#endif
  return 0;
}

}  // namespace mocap::daemon
