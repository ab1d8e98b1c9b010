#include "mocap/rig/codec/cia402.hpp"

#include <stdexcept>
#include <vector>

namespace mocap::rig::codec::cia402 {

namespace {

// Writes/reads `bits` of `value` little-endian at `bit_offset` (byte aligned mappings only).
void put_field(CanFrame& frame, int byte_offset, int bits, std::uint32_t value) {
  for (int i = 0; i < bits / 8; ++i)
    frame.data[static_cast<std::size_t>(byte_offset + i)] =
        static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF);
}

std::uint32_t get_field(const CanFrame& frame, int byte_offset, int bits) {
  std::uint32_t value = 0;
  for (int i = 0; i < bits / 8; ++i)
    value |= std::uint32_t{frame.data[static_cast<std::size_t>(byte_offset + i)]} << (8 * i);
  return value;
}

int mapped_bytes(const std::vector<PdoEntry>& mapping) {
  int bytes = 0;
  for (const PdoEntry& entry : mapping) bytes += entry.bits / 8;
  return bytes;
}

// Sign-extends a `bits`-wide field so that a 16-bit position mapping still decodes negatives.
std::int32_t sign_extend(std::uint32_t value, int bits) {
  if (bits >= 32) return static_cast<std::int32_t>(value);
  const std::uint32_t sign = 1u << (bits - 1);
  return static_cast<std::int32_t>((value ^ sign) - sign);
}

// Both PDOs of this profile carry a 16-bit word (RPDO: controlword, TPDO: statusword) and a
// position (target, actual), at the places the rig file's mapping gives them.
struct PdoLayout {
  std::uint16_t cob_id_base;  // + node id
  const std::vector<PdoEntry>& mapping;
  std::uint16_t word_index;
  std::uint16_t position_index;
};

struct PdoValues {
  int node_id = 0;
  std::uint16_t word = 0;
  std::int32_t position = 0;
};

PdoLayout rpdo_layout(const Cia402Settings& settings) {
  return {settings.rpdo_cob_id_base, settings.rpdo_mapping, kControlword, kTargetPosition};
}

PdoLayout tpdo_layout(const Cia402Settings& settings) {
  return {settings.tpdo_cob_id_base, settings.tpdo_mapping, kStatusword, kPositionActual};
}

CanFrame encode_pdo(const PdoLayout& layout, const PdoValues& values) {
  CanFrame out;
  out.id = layout.cob_id_base + static_cast<std::uint32_t>(values.node_id);
  out.length = static_cast<std::uint8_t>(mapped_bytes(layout.mapping));
  int offset = 0;
  for (const PdoEntry& entry : layout.mapping) {
    std::uint32_t value = 0;
    if (entry.index == layout.word_index) value = values.word;
    if (entry.index == layout.position_index) value = static_cast<std::uint32_t>(values.position);
    put_field(out, offset, entry.bits, value);
    offset += entry.bits / 8;
  }
  return out;
}

// nullopt for a frame that is not this kind of PDO (id outside base + 1..127, or a length
// other than the mapping's).
std::optional<PdoValues> decode_pdo(const PdoLayout& layout, const CanFrame& frame) {
  if (frame.remote || frame.id <= layout.cob_id_base || frame.id > layout.cob_id_base + 127u ||
      frame.length != mapped_bytes(layout.mapping))
    return std::nullopt;
  PdoValues out;
  out.node_id = static_cast<int>(frame.id - layout.cob_id_base);
  int offset = 0;
  for (const PdoEntry& entry : layout.mapping) {
    std::uint32_t value = get_field(frame, offset, entry.bits);
    if (entry.index == layout.word_index) out.word = static_cast<std::uint16_t>(value);
    if (entry.index == layout.position_index) out.position = sign_extend(value, entry.bits);
    offset += entry.bits / 8;
  }
  return out;
}

// Rpdo and Tpdo both list node id, word, position, in that order.
template <typename Pdo>
std::optional<Pdo> decode_pdo_as(const PdoLayout& layout, const CanFrame& frame) {
  const std::optional<PdoValues> values = decode_pdo(layout, frame);
  if (!values) return std::nullopt;
  return Pdo{values->node_id, values->word, values->position};
}

}  // namespace

DriveState drive_state(std::uint16_t statusword) {
  if ((statusword & 0x4F) == 0x00) return DriveState::not_ready_to_switch_on;
  if ((statusword & 0x4F) == 0x40) return DriveState::switch_on_disabled;
  if ((statusword & 0x6F) == 0x21) return DriveState::ready_to_switch_on;
  if ((statusword & 0x6F) == 0x23) return DriveState::switched_on;
  if ((statusword & 0x6F) == 0x27) return DriveState::operation_enabled;
  if ((statusword & 0x6F) == 0x07) return DriveState::quick_stop_active;
  if ((statusword & 0x4F) == 0x0F) return DriveState::fault_reaction_active;
  if ((statusword & 0x4F) == 0x08) return DriveState::fault;
  return DriveState::not_ready_to_switch_on;  // undefined combinations: treat as not ready
}

const char* to_string(DriveState state) {
  switch (state) {
    case DriveState::not_ready_to_switch_on:
      return "not ready to switch on";
    case DriveState::switch_on_disabled:
      return "switch on disabled";
    case DriveState::ready_to_switch_on:
      return "ready to switch on";
    case DriveState::switched_on:
      return "switched on";
    case DriveState::operation_enabled:
      return "operation enabled";
    case DriveState::quick_stop_active:
      return "quick stop active";
    case DriveState::fault_reaction_active:
      return "fault reaction active";
    case DriveState::fault:
      return "fault";
  }
  return "?";
}

std::uint16_t statusword_for(DriveState state) {
  constexpr std::uint16_t voltage_enabled = 0x0010;
  switch (state) {
    case DriveState::not_ready_to_switch_on:
      return 0x0000;
    case DriveState::switch_on_disabled:
      return 0x0040;
    case DriveState::ready_to_switch_on:
      return 0x0021 | voltage_enabled;
    case DriveState::switched_on:
      return 0x0023 | voltage_enabled;
    case DriveState::operation_enabled:
      return 0x0027 | voltage_enabled;
    case DriveState::quick_stop_active:
      return 0x0007 | voltage_enabled;
    case DriveState::fault_reaction_active:
      return 0x000F | voltage_enabled;
    case DriveState::fault:
      return 0x0008;
  }
  return 0;
}

CanFrame nmt(NmtCommand command, int node_id) {
  CanFrame out;
  out.id = 0x000;
  out.length = 2;
  out.data[0] = static_cast<std::uint8_t>(command);
  out.data[1] = static_cast<std::uint8_t>(node_id);
  return out;
}

CanFrame sync(const Cia402Settings& settings) {
  CanFrame out;
  out.id = settings.sync_cob_id;
  out.length = 0;
  return out;
}

CanFrame sdo_download(int node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                      int size_bytes) {
  // Command specifier: initiate download, expedited, size indicated; n = 4 - size unused bytes.
  std::uint8_t specifier = 0;
  switch (size_bytes) {
    case 1:
      specifier = 0x2F;
      break;
    case 2:
      specifier = 0x2B;
      break;
    case 4:
      specifier = 0x23;
      break;
    default:
      throw std::invalid_argument("SDO expedited download takes 1, 2 or 4 bytes");
  }
  CanFrame out;
  out.id = 0x600 + static_cast<std::uint32_t>(node_id);
  out.length = 8;
  out.data[0] = specifier;
  out.data[1] = static_cast<std::uint8_t>(index & 0xFF);
  out.data[2] = static_cast<std::uint8_t>(index >> 8);
  out.data[3] = subindex;
  put_field(out, 4, size_bytes * 8, value);
  return out;
}

CanFrame encode_rpdo(const Cia402Settings& settings, const Rpdo& rpdo) {
  return encode_pdo(rpdo_layout(settings), {rpdo.node_id, rpdo.controlword, rpdo.target_position});
}

std::optional<Rpdo> decode_rpdo(const Cia402Settings& settings, const CanFrame& frame) {
  return decode_pdo_as<Rpdo>(rpdo_layout(settings), frame);
}

CanFrame encode_tpdo(const Cia402Settings& settings, const Tpdo& tpdo) {
  return encode_pdo(tpdo_layout(settings), {tpdo.node_id, tpdo.statusword, tpdo.position_actual});
}

std::optional<Tpdo> decode_tpdo(const Cia402Settings& settings, const CanFrame& frame) {
  return decode_pdo_as<Tpdo>(tpdo_layout(settings), frame);
}

std::uint16_t PowerStateMachine::next_controlword(std::uint16_t statusword) {
  const DriveState state = drive_state(statusword);
  std::uint16_t next = controlword::disable_voltage;
  if (goal_ == Goal::quick_stop) {
    next = controlword::quick_stop;
  } else if (state == DriveState::fault) {
    // Fault reset acts on the rising edge of bit 7: drop it for one cycle after sending it.
    next = last_sent_ == controlword::fault_reset ? controlword::disable_voltage
                                                  : controlword::fault_reset;
  } else if (goal_ == Goal::disabled) {
    next = controlword::shutdown;
  } else {
    switch (state) {
      case DriveState::switch_on_disabled:
        next = controlword::shutdown;
        break;
      case DriveState::ready_to_switch_on:
        next = controlword::switch_on;
        break;
      case DriveState::switched_on:
      case DriveState::operation_enabled:
        next = controlword::enable_operation;
        break;
      // Leaving quick stop goes through "switch on disabled".
      case DriveState::quick_stop_active:
        next = controlword::disable_voltage;
        break;
      default:
        next = controlword::disable_voltage;
        break;
    }
  }
  last_sent_ = next;
  return next;
}

bool PowerStateMachine::reached(std::uint16_t statusword) const {
  const DriveState state = drive_state(statusword);
  switch (goal_) {
    case Goal::operation_enabled:
      return state == DriveState::operation_enabled;
    case Goal::disabled:
      return state == DriveState::ready_to_switch_on || state == DriveState::switch_on_disabled;
    case Goal::quick_stop:
      return state == DriveState::quick_stop_active || state == DriveState::switch_on_disabled;
  }
  return false;
}

}  // namespace mocap::rig::codec::cia402
