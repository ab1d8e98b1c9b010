#pragma once
// Parsing of one [[dds]] block (dds_settings.hpp). Everything that needs only the text is
// checked here, located as "file:line:column: dds[N].key: problem"; what needs the loaded clips
// (clip, loop availability, the bones' frame names) or the host (the network interface) is
// checked when the publications are built (dds_publisher.hpp), with the locations kept in
// DdsSettings.

#include <cstddef>
#include <string>

#include <toml++/toml.h>

#include "dds_settings.hpp"

namespace mocap::daemon {

// Whether this mocapd was built with DDS output (CMake option MOCAP_WITH_DDS, Cyclone DDS).
// Without it every [[dds]] block is a config error.
bool dds_built_in() noexcept;

// Throws ConfigError (config.hpp).
DdsSettings parse_dds_table(const std::string& file, const toml::table& table, std::size_t index);

// Why `text` is not a ROS 2 name made of tokens [A-Za-z_][A-Za-z0-9_]* separated by single '/'
// (no '/' at either end), or an empty string when it is.
std::string ros_tokens_problem(const std::string& text);

}  // namespace mocap::daemon
