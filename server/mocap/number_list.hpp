#pragma once
// Comma-separated number lists given on the command line ("0,10,20", "0.0,0.5,1.25").

#include <cstddef>
#include <string_view>
#include <vector>

namespace mocap::cli {

// Throws UsageError naming `option` and the offending item for anything but non-negative
// integers separated by commas (spaces around items are allowed).
std::vector<std::size_t> parse_index_list(std::string_view text, std::string_view option);

// Same for finite decimal numbers (e.g. 1.25, -3, 2e-3).
std::vector<double> parse_number_list(std::string_view text, std::string_view option);

}  // namespace mocap::cli
