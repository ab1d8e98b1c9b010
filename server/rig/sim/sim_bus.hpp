#pragma once
// Private to the sim backend: the simulated devices and buses shared by its host side
// (sim_backend.cpp) and device side (sim_devices.cpp).

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/sim/cia402_drive.hpp"
#include "mocap/rig/sim/servo_model.hpp"
#include "mocap/rig/sim/sim_backend.hpp"

namespace mocap::rig::sim {

namespace odrive = codec::odrive;
namespace cia402 = codec::cia402;

constexpr std::uint32_t kOdriveEstopRequested = 0x4000;  // axis error bit (firmware 0.5)
constexpr std::uint32_t kMitReplyId = can_driver::kMitReplyId;

// Device side of one actuator (what the firmware would hold).
struct SimBackend::Device {
  Device(std::size_t index, const ActuatorConfig* actuator_config, ServoModel model)
      : actuator(index), config(actuator_config), servo(model) {}
  std::size_t actuator;
  const ActuatorConfig* config;
  ServoModel servo;
  // ODrive
  odrive::AxisState axis_state = odrive::AxisState::idle;
  std::uint32_t axis_error = 0;
  // CiA 402
  std::optional<Cia402Drive> cia402;
};

// A transport: the devices on it and the frames they send back to the host.
struct SimBackend::Bus {
  const TransportConfig* transport;
  std::vector<Device*> devices;
  std::vector<codec::CanFrame> replies;
  // Host side
  std::map<std::size_t, cia402::PowerStateMachine> power;  // by actuator
  std::map<std::size_t, std::uint16_t> statusword;         // by actuator, last decoded
  std::map<std::size_t, std::int32_t> actual_counts;       // by actuator, last decoded
  std::vector<std::int32_t> hid_slots;                     // last report sent
  bool output_frozen = false;                              // HID after e-stop
};

}  // namespace mocap::rig::sim
