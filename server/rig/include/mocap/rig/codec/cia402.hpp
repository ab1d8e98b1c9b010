#pragma once
// CANopen (CiA 301) framing and the CiA 402 drive profile in cyclic synchronous position mode:
// NMT, SYNC, SDO expedited download, RPDO (controlword + target position) and TPDO
// (statusword + position actual value) packing according to the rig file's PDO mapping.

#include <cstdint>
#include <optional>

#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::codec::cia402 {

enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};

// Controlword commands (CiA 402 object 0x6040).
namespace controlword {
constexpr std::uint16_t disable_voltage = 0x0000;
constexpr std::uint16_t quick_stop = 0x0002;
constexpr std::uint16_t shutdown = 0x0006;
constexpr std::uint16_t switch_on = 0x0007;
constexpr std::uint16_t enable_operation = 0x000F;
constexpr std::uint16_t fault_reset = 0x0080;
}  // namespace controlword

constexpr std::uint16_t kControlword = 0x6040;
constexpr std::uint16_t kStatusword = 0x6041;
constexpr std::uint16_t kModesOfOperation = 0x6060;
constexpr std::uint16_t kPositionActual = 0x6064;
constexpr std::uint16_t kTargetPosition = 0x607A;
constexpr std::int8_t kCyclicSynchronousPosition = 8;

// Statusword (0x6041) decoded into the CiA 402 power state machine state.
enum class DriveState {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
};
DriveState drive_state(std::uint16_t statusword);
const char* to_string(DriveState state);
// A statusword a drive in `state` would report (voltage enabled); used by the simulator.
std::uint16_t statusword_for(DriveState state);

CanFrame nmt(NmtCommand command, int node_id);  // id 0x000, [command, node]
CanFrame sync(const Cia402Settings& settings);  // no data
// Expedited SDO download (write) of 1, 2 or 4 bytes to the node's object dictionary.
CanFrame sdo_download(int node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                      int size_bytes);

struct Rpdo {
  int node_id = 0;
  std::uint16_t controlword = 0;
  std::int32_t target_position = 0;
};
struct Tpdo {
  int node_id = 0;
  std::uint16_t statusword = 0;
  std::int32_t position_actual = 0;
};

CanFrame encode_rpdo(const Cia402Settings& settings, const Rpdo& rpdo);
std::optional<Rpdo> decode_rpdo(const Cia402Settings& settings, const CanFrame& frame);
CanFrame encode_tpdo(const Cia402Settings& settings, const Tpdo& tpdo);
std::optional<Tpdo> decode_tpdo(const Cia402Settings& settings, const CanFrame& frame);

// Drives the power state machine towards a goal: given the latest statusword, says which
// controlword to send next (0x06 -> 0x07 -> 0x0F to enable; fault reset with a rising edge).
class PowerStateMachine {
 public:
  enum class Goal { operation_enabled, disabled, quick_stop };

  void set_goal(Goal goal) { goal_ = goal; }
  Goal goal() const { return goal_; }
  std::uint16_t next_controlword(std::uint16_t statusword);
  // True once the drive reports the state the goal asks for.
  bool reached(std::uint16_t statusword) const;

 private:
  Goal goal_ = Goal::disabled;
  std::uint16_t last_sent_ = controlword::disable_voltage;
};

}  // namespace mocap::rig::codec::cia402
