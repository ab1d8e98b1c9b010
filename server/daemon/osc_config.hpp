#pragma once
// Parsing of one [[osc]] block (osc_settings.hpp). Everything that needs only the text is
// checked here, located as "file:line:column: osc[N].key: problem"; what needs the loaded clips
// (clip, bone names, loop availability) and the host's name lookup is checked when the outputs
// are built (osc_publisher.hpp), with the locations kept in OscSettings.

#include <cstddef>
#include <string>

#include <toml++/toml.h>

#include "osc_settings.hpp"

namespace mocap::daemon {

// Whether this mocapd was built with OSC output (CMake option MOCAP_WITH_OSC, liblo). Without
// it every [[osc]] block is a config error.
bool osc_built_in() noexcept;

// Throws ConfigError (config.hpp).
OscSettings parse_osc_table(const std::string& file, const toml::table& table, std::size_t index);

// Why `part` cannot be a part of an OSC address (empty, or a byte OSC 1.0 reserves: space
// # * , / ? [ ] { } or a control byte), or an empty string when it can.
std::string osc_address_part_problem(const std::string& part);

}  // namespace mocap::daemon
