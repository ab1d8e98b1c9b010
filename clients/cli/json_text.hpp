#pragma once
// JSON text in the exact spelling of Python's json.dumps defaults (", " and ": " separators,
// ensure_ascii, repr floats), so mocapctl output compares byte for byte with `mocap sample`.

#include <string>
#include <string_view>

namespace mocap::ctl {

// Shortest round-trip text of a finite double like Python's repr: "0.0", "1.5", "1e-05".
std::string format_double(double value);

// `text` as a JSON string literal with \uXXXX escapes for everything outside printable ASCII.
std::string json_quote(std::string_view text);

}  // namespace mocap::ctl
