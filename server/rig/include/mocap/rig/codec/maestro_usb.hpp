#pragma once
// Pololu Maestro native USB interface: vendor control transfers (no serial port). Each
// function describes one transfer; a USB backend hands it to libusb_control_transfer.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace mocap::rig::codec {

constexpr std::uint16_t kMaestroVendorId = 0x1FFB;
constexpr std::uint16_t kMicroMaestro6 = 0x0089;
constexpr std::uint16_t kMiniMaestro12 = 0x008A;
constexpr std::uint16_t kMiniMaestro18 = 0x008B;
constexpr std::uint16_t kMiniMaestro24 = 0x008C;

// 6/12/18/24 for the known product ids, 0 otherwise.
int maestro_channel_count(std::uint16_t product_id);

}  // namespace mocap::rig::codec

namespace mocap::rig::codec::maestro {

constexpr std::uint8_t kVendorOut = 0x40;  // host to device, vendor request, device recipient
constexpr std::uint8_t kVendorIn = 0xC0;   // device to host, vendor request, device recipient

enum class Request : std::uint8_t {
  get_variables = 0x83,
  set_servo_variable = 0x84,  // speed, or acceleration when wIndex has bit 7 set
  set_target = 0x85,
  clear_errors = 0x86,
  get_servo_settings = 0x87,  // Mini Maestro: servo status array
};

struct ControlTransfer {
  std::uint8_t request_type = kVendorOut;
  std::uint8_t request = 0;
  std::uint16_t value = 0;
  std::uint16_t index = 0;
  std::uint16_t length = 0;  // bytes to read (IN transfers); 0 for OUT transfers
  friend bool operator==(const ControlTransfer&, const ControlTransfer&) = default;
};

// target in quarter-microseconds; 0 tells the channel to stop sending pulses.
ControlTransfer set_target(int channel, std::uint16_t quarter_us);
// Microseconds rounded to the nearest quarter (clamped to 0..16383.75 us).
ControlTransfer set_target_us(int channel, double microseconds);
ControlTransfer set_speed(int channel, std::uint16_t speed);  // units of 0.25 us / 10 ms
ControlTransfer set_acceleration(int channel, std::uint16_t acceleration);
ControlTransfer clear_errors();

// Read of the servo states: on the Micro Maestro the variables block (0x83) embeds them, on
// the Mini Maestros they come from 0x87.
struct StateRead {
  ControlTransfer transfer;
  std::size_t servo_status_offset = 0;  // where the ServoStatus array starts in the reply
  int channels = 0;
};
StateRead get_state(std::uint16_t product_id);

struct ServoStatus {
  std::uint16_t position = 0;  // quarter-microseconds
  std::uint16_t target = 0;
  std::uint16_t speed = 0;
  std::uint8_t acceleration = 0;
  friend bool operator==(const ServoStatus&, const ServoStatus&) = default;
};
constexpr std::size_t kServoStatusSize = 7;  // packed: u16 position, target, speed; u8 accel

// Throws std::invalid_argument when the reply is too short.
std::vector<ServoStatus> decode_state(const StateRead& read, std::span<const std::uint8_t> reply);
// The reply a device with these servo states would send (simulator, tests).
std::vector<std::uint8_t> encode_state(const StateRead& read, std::span<const ServoStatus> servos);

}  // namespace mocap::rig::codec::maestro
