#pragma once
// ODrive "CAN Simple" protocol: arbitration id = node_id << 5 | command id, little-endian
// payloads. Pure encode/decode functions.

#include <cstdint>
#include <optional>

#include "mocap/rig/codec/can_frame.hpp"

namespace mocap::rig::codec::odrive {

enum class Command : std::uint8_t {
  heartbeat = 0x01,
  estop = 0x02,
  set_axis_state = 0x07,
  get_encoder_estimates = 0x09,
  set_controller_mode = 0x0B,
  set_input_pos = 0x0C,
  clear_errors = 0x18,
};

enum class AxisState : std::uint32_t { undefined = 0, idle = 1, closed_loop_control = 8 };
enum class ControlMode : std::uint32_t { voltage = 0, torque = 1, velocity = 2, position = 3 };
enum class InputMode : std::uint32_t {
  inactive = 0,
  passthrough = 1,
  vel_ramp = 2,
  pos_filter = 3,
  trap_traj = 5,
};

constexpr int kMaxNodeId = 0x3F;
constexpr std::uint32_t arbitration_id(int node_id, Command command) {
  return (static_cast<std::uint32_t>(node_id) << 5) | static_cast<std::uint32_t>(command);
}
constexpr int node_of(std::uint32_t id) { return static_cast<int>(id >> 5); }
constexpr Command command_of(std::uint32_t id) { return static_cast<Command>(id & 0x1F); }

// Feed-forward terms are sent as int16 × 0.001; out-of-range values are clamped.
CanFrame set_input_pos(int node_id, float position_turns, double velocity_ff_turns_s = 0.0,
                       double torque_ff_nm = 0.0);
CanFrame set_axis_state(int node_id, AxisState state);
CanFrame set_controller_mode(int node_id, ControlMode control, InputMode input);
CanFrame estop(int node_id);
CanFrame clear_errors(int node_id);
CanFrame request_encoder_estimates(int node_id);  // RTR
CanFrame heartbeat(int node_id, std::uint32_t axis_error, AxisState state,
                   std::uint8_t procedure_result = 0, bool trajectory_done = true);
CanFrame encoder_estimates(int node_id, float position_turns, float velocity_turns_s);

struct InputPos {
  int node_id = 0;
  float position_turns = 0.0f;
  double velocity_ff_turns_s = 0.0;
  double torque_ff_nm = 0.0;
};
struct Heartbeat {
  int node_id = 0;
  std::uint32_t axis_error = 0;
  AxisState axis_state = AxisState::undefined;
  std::uint8_t procedure_result = 0;
  bool trajectory_done = false;
};
struct EncoderEstimates {
  int node_id = 0;
  float position_turns = 0.0f;
  float velocity_turns_s = 0.0f;
};

// Each decoder returns nullopt when the frame is not that message (id or length mismatch).
std::optional<InputPos> decode_set_input_pos(const CanFrame& frame);
std::optional<AxisState> decode_set_axis_state(const CanFrame& frame);
std::optional<Heartbeat> decode_heartbeat(const CanFrame& frame);
std::optional<EncoderEstimates> decode_encoder_estimates(const CanFrame& frame);

}  // namespace mocap::rig::codec::odrive
