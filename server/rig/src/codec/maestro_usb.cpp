#include "mocap/rig/codec/maestro_usb.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "byte_io.hpp"

namespace mocap::rig::codec {

int maestro_channel_count(std::uint16_t product_id) {
  switch (product_id) {
    case kMicroMaestro6:
      return 6;
    case kMiniMaestro12:
      return 12;
    case kMiniMaestro18:
      return 18;
    case kMiniMaestro24:
      return 24;
    default:
      return 0;
  }
}

}  // namespace mocap::rig::codec

namespace mocap::rig::codec::maestro {

namespace {

ControlTransfer out_request(Request request, std::uint16_t value, std::uint16_t index) {
  return {kVendorOut, static_cast<std::uint8_t>(request), value, index, 0};
}

// Micro Maestro variables: stack/call-stack pointers, errors, program counter, 3 buffer words,
// 32-word stack, 10-word call stack, scriptDone + padding byte; then 6 servo statuses.
constexpr std::size_t kMicroServoOffset = 1 + 1 + 2 + 2 + 6 + 64 + 20 + 1 + 1;

}  // namespace

ControlTransfer set_target(int channel, std::uint16_t quarter_us) {
  return out_request(Request::set_target, quarter_us, static_cast<std::uint16_t>(channel));
}

ControlTransfer set_target_us(int channel, double microseconds) {
  double quarters = std::isfinite(microseconds) ? std::round(microseconds * 4.0) : 0.0;
  return set_target(channel, static_cast<std::uint16_t>(std::clamp(quarters, 0.0, 65535.0)));
}

ControlTransfer set_speed(int channel, std::uint16_t speed) {
  return out_request(Request::set_servo_variable, speed, static_cast<std::uint16_t>(channel));
}

ControlTransfer set_acceleration(int channel, std::uint16_t acceleration) {
  return out_request(Request::set_servo_variable, acceleration,
                     static_cast<std::uint16_t>(channel | 0x80));
}

ControlTransfer clear_errors() { return out_request(Request::clear_errors, 0, 0); }

StateRead get_state(std::uint16_t product_id) {
  const int channels = maestro_channel_count(product_id);
  if (channels == 0) throw std::invalid_argument("not a Maestro product id");
  StateRead read;
  read.channels = channels;
  if (product_id == kMicroMaestro6) {
    read.servo_status_offset = kMicroServoOffset;
    read.transfer = {kVendorIn, static_cast<std::uint8_t>(Request::get_variables), 0, 0,
                     static_cast<std::uint16_t>(kMicroServoOffset + 6 * kServoStatusSize)};
  } else {
    read.servo_status_offset = 0;
    read.transfer = {kVendorIn, static_cast<std::uint8_t>(Request::get_servo_settings), 0, 0,
                     static_cast<std::uint16_t>(channels * kServoStatusSize)};
  }
  return read;
}

std::vector<ServoStatus> decode_state(const StateRead& read, std::span<const std::uint8_t> reply) {
  const std::size_t needed =
      read.servo_status_offset + static_cast<std::size_t>(read.channels) * kServoStatusSize;
  if (reply.size() < needed)
    throw std::invalid_argument("Maestro state reply is " + std::to_string(reply.size()) +
                                " bytes, expected at least " + std::to_string(needed));
  std::vector<ServoStatus> servos(static_cast<std::size_t>(read.channels));
  for (std::size_t i = 0; i < servos.size(); ++i) {
    const std::uint8_t* in = &reply[read.servo_status_offset + i * kServoStatusSize];
    servos[i] = {detail::get_u16_le(in), detail::get_u16_le(in + 2), detail::get_u16_le(in + 4),
                 in[6]};
  }
  return servos;
}

std::vector<std::uint8_t> encode_state(const StateRead& read, std::span<const ServoStatus> servos) {
  if (servos.size() != static_cast<std::size_t>(read.channels))
    throw std::invalid_argument("Maestro state needs one status per channel");
  std::vector<std::uint8_t> reply(read.transfer.length, 0);
  for (std::size_t i = 0; i < servos.size(); ++i) {
    std::uint8_t* out = &reply[read.servo_status_offset + i * kServoStatusSize];
    detail::put_u16_le(out, servos[i].position);
    detail::put_u16_le(out + 2, servos[i].target);
    detail::put_u16_le(out + 4, servos[i].speed);
    out[6] = servos[i].acceleration;
  }
  return reply;
}

}  // namespace mocap::rig::codec::maestro
