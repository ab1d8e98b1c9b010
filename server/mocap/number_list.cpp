#include "number_list.hpp"

#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

#include "command.hpp"

namespace mocap::cli {

namespace {

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

// Calls parse_item on each comma-separated item; `what` describes a valid item.
template <typename T, typename ParseItem>
std::vector<T> parse_list(std::string_view text, std::string_view option, const char* what,
                          ParseItem parse_item) {
  std::vector<T> values;
  if (trimmed(text).empty())
    throw UsageError(std::string(option) + ": expected a comma-separated list of " + what +
                     ", got nothing");
  std::size_t position = 0;
  while (true) {
    const std::size_t comma = text.find(',', position);
    const std::string_view item = trimmed(text.substr(
        position, comma == std::string_view::npos ? std::string_view::npos : comma - position));
    T value{};
    if (item.empty() || !parse_item(item, value))
      throw UsageError(std::string(option) + ": item " + std::to_string(values.size() + 1) + " '" +
                       std::string(item) + "' is not " + what);
    values.push_back(value);
    if (comma == std::string_view::npos) break;
    position = comma + 1;
  }
  return values;
}

}  // namespace

std::vector<std::size_t> parse_index_list(std::string_view text, std::string_view option) {
  return parse_list<std::size_t>(text, option, "a non-negative integer",
                                 [](std::string_view item, std::size_t& value) {
                                   const char* end = item.data() + item.size();
                                   const auto [ptr, ec] = std::from_chars(item.data(), end, value);
                                   return ec == std::errc{} && ptr == end;
                                 });
}

std::vector<double> parse_number_list(std::string_view text, std::string_view option) {
  return parse_list<double>(text, option, "a finite number",
                            [](std::string_view item, double& value) {
                              if (item.front() == '+') item.remove_prefix(1);
                              const char* end = item.data() + item.size();
                              const auto [ptr, ec] = std::from_chars(item.data(), end, value);
                              return ec == std::errc{} && ptr == end && std::isfinite(value);
                            });
}

}  // namespace mocap::cli
