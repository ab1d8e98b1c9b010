#include "mocap/rig/codec/hid_report.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace mocap::rig::codec::hid {

std::size_t report_size(const HidReportLayout& layout) {
  return 1 + 2 * static_cast<std::size_t>(layout.slots);
}

std::vector<std::uint8_t> encode_report(const HidReportLayout& layout,
                                        std::span<const std::int32_t> slot_values) {
  if (slot_values.size() != static_cast<std::size_t>(layout.slots))
    throw std::invalid_argument("HID report needs " + std::to_string(layout.slots) +
                                " slot values, got " + std::to_string(slot_values.size()));
  const bool is_signed = layout.sample_type == SampleType::int16;
  std::vector<std::uint8_t> report(report_size(layout));
  report[0] = layout.report_id;
  for (std::size_t slot = 0; slot < slot_values.size(); ++slot) {
    const std::int32_t value = is_signed ? std::clamp(slot_values[slot], -32768, 32767)
                                         : std::clamp(slot_values[slot], 0, 65535);
    const auto bits = static_cast<std::uint16_t>(value);
    const auto low = static_cast<std::uint8_t>(bits & 0xFF);
    const auto high = static_cast<std::uint8_t>(bits >> 8);
    std::uint8_t* out = &report[1 + 2 * slot];
    out[0] = layout.byte_order == ByteOrder::little ? low : high;
    out[1] = layout.byte_order == ByteOrder::little ? high : low;
  }
  return report;
}

std::vector<std::int32_t> decode_report(const HidReportLayout& layout,
                                        std::span<const std::uint8_t> report) {
  if (report.size() != report_size(layout))
    throw std::invalid_argument("HID report is " + std::to_string(report.size()) +
                                " bytes, layout expects " + std::to_string(report_size(layout)));
  if (report[0] != layout.report_id)
    throw std::invalid_argument("HID report id " + std::to_string(report[0]) + ", expected " +
                                std::to_string(layout.report_id));
  std::vector<std::int32_t> values(static_cast<std::size_t>(layout.slots));
  for (std::size_t slot = 0; slot < values.size(); ++slot) {
    const std::uint8_t* in = &report[1 + 2 * slot];
    const std::uint16_t bits = layout.byte_order == ByteOrder::little
                                   ? static_cast<std::uint16_t>(in[0] | (in[1] << 8))
                                   : static_cast<std::uint16_t>((in[0] << 8) | in[1]);
    values[slot] = layout.sample_type == SampleType::int16 ? static_cast<std::int16_t>(bits)
                                                           : static_cast<std::int32_t>(bits);
  }
  return values;
}

}  // namespace mocap::rig::codec::hid
