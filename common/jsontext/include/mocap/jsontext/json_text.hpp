#pragma once
// JSON text in the exact spelling of Python's json.dumps defaults (ensure_ascii, repr floats), so
// the output of `mocap` and `mocapctl` compares byte for byte with reference files and each other.

#include <string>
#include <string_view>

namespace mocap::jsontext {

// Shortest round-trip text of `value` spelled like Python's repr(float): "0.0", "1.5",
// "1e-05", "1e+16", "NaN", "Infinity", "-Infinity".
std::string format_double(double value);

// `text` as a JSON string literal: \uXXXX escapes (UTF-16 surrogate pairs above U+FFFF) for
// everything outside printable ASCII; each malformed UTF-8 byte becomes U+FFFD.
std::string json_quote(std::string_view text);

}  // namespace mocap::jsontext
