#pragma once
// HID output report for servo boards: report id byte first, then one int16/uint16 position per
// slot in the configured byte order.

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::codec::hid {

// Report size in bytes, report id included.
std::size_t report_size(const HidReportLayout& layout);

// `slot_values` must hold layout.slots values; each is clamped to the sample type's range.
std::vector<std::uint8_t> encode_report(const HidReportLayout& layout,
                                        std::span<const std::int32_t> slot_values);

// Throws std::invalid_argument when the size or report id does not match the layout.
std::vector<std::int32_t> decode_report(const HidReportLayout& layout,
                                        std::span<const std::uint8_t> report);

}  // namespace mocap::rig::codec::hid
