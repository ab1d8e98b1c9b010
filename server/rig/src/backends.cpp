#include "mocap/rig/backends.hpp"

#include <algorithm>
#include <cctype>
#include <iterator>
#include <stdexcept>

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

namespace mocap::rig {

namespace {
// Every kind a build can have; built_in_backends() lists those this one has.
constexpr std::string_view kKinds[] = {"sim", "socketcan", "hid", "usb"};
}  // namespace

std::vector<std::string_view> built_in_backends() {
  std::vector<std::string_view> kinds;
#if MOCAP_RIG_HAS_SIM
  kinds.push_back("sim");
#endif
#if MOCAP_RIG_HAS_SOCKETCAN
  kinds.push_back("socketcan");
#endif
#if MOCAP_RIG_HAS_HID
  kinds.push_back("hid");
#endif
#if MOCAP_RIG_HAS_USB
  kinds.push_back("usb");
#endif
  return kinds;
}

std::unique_ptr<ActuatorBackend> make_backend(std::string_view kind, const RigConfig& config,
                                              [[maybe_unused]] const BackendOptions& options) {
#if MOCAP_RIG_HAS_SIM
  if (kind == "sim") return std::make_unique<sim::SimBackend>(config);
#endif
#if MOCAP_RIG_HAS_SOCKETCAN
  if (kind == "socketcan") return std::make_unique<socketcan::SocketCanBackend>(config);
#endif
#if MOCAP_RIG_HAS_HID
  if (kind == "hid") {
    hid::HidOptions hid_options;
    hid_options.path_override = options.hid_path;
    return std::make_unique<hid::HidBackend>(config, hid_options);
  }
#endif
#if MOCAP_RIG_HAS_USB
  if (kind == "usb") return std::make_unique<usb::MaestroBackend>(config);
#endif
  std::string built_in;
  for (std::string_view name : built_in_backends())
    built_in += (built_in.empty() ? "" : ", ") + std::string(name);
  if (built_in.empty()) built_in = "none";
  const std::string quoted = "\"" + std::string(kind) + "\"";
  if (std::find(std::begin(kKinds), std::end(kKinds), kind) == std::end(kKinds))
    throw std::invalid_argument("unknown rig backend " + quoted + " (built in: " + built_in + ")");
  std::string option = "MOCAP_RIG_";
  for (char c : kind) option += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  throw std::invalid_argument("rig backend " + quoted + " is not built in (CMake option " + option +
                              "; built in: " + built_in + ")");
}

}  // namespace mocap::rig
