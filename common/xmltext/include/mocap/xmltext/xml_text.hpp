// XML text for the few XML files the project writes (URDF, JUnit reports, Cyclone DDS's
// configuration): one escaping rule for all of them.
#pragma once

#include <string>
#include <string_view>

namespace mocap::xmltext {

// `text` escaped for XML 1.0 character data and attribute values: & < > " ' as entities, tab,
// newline and carriage return as character references (kept even inside attribute values),
// control characters XML cannot hold and malformed UTF-8 bytes as U+FFFD (a name or an error
// text may contain anything).
std::string xml_escape(std::string_view text);

}  // namespace mocap::xmltext
