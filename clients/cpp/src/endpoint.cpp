#include "mocap/client/endpoint.hpp"

#include <charconv>
#include <stdexcept>
#include <system_error>

namespace mocap::client {

namespace {

constexpr std::string_view kUnixPrefix = "unix:";

[[noreturn]] void reject(std::string_view text, const std::string& why) {
  throw std::invalid_argument("server address '" + std::string(text) + "': " + why +
                              " (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)");
}

std::uint16_t parse_port(std::string_view text, std::string_view port) {
  unsigned value = 0;
  const char* end = port.data() + port.size();
  const auto [ptr, ec] = std::from_chars(port.data(), end, value);
  if (port.empty() || ec != std::errc{} || ptr != end || value == 0 || value > 65535)
    reject(text, "port '" + std::string(port) + "' is not a number in 1..65535");
  return static_cast<std::uint16_t>(value);
}

}  // namespace

std::string Endpoint::to_string() const {
  if (kind == Kind::unix_socket) return std::string(kUnixPrefix) + path;
  const bool bracket = host.find(':') != std::string::npos;
  return (bracket ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

Endpoint parse_endpoint(std::string_view text) {
  Endpoint endpoint;
  if (text.starts_with(kUnixPrefix)) {
    endpoint.kind = Endpoint::Kind::unix_socket;
    endpoint.path = std::string(text.substr(kUnixPrefix.size()));
    if (endpoint.path.empty()) reject(text, "empty socket path");
    return endpoint;
  }
  std::string_view port;
  if (text.starts_with('[')) {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos) reject(text, "missing ']' after the IPv6 address");
    endpoint.host = std::string(text.substr(1, close - 1));
    const std::string_view rest = text.substr(close + 1);
    if (!rest.starts_with(':')) reject(text, "missing ':port' after ']'");
    port = rest.substr(1);
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) reject(text, "missing ':port'");
    endpoint.host = std::string(text.substr(0, colon));
    if (endpoint.host.find(':') != std::string::npos)
      reject(text, "an IPv6 address needs brackets");
    port = text.substr(colon + 1);
  }
  if (endpoint.host.empty()) reject(text, "empty host");
  endpoint.port = parse_port(text, port);
  return endpoint;
}

}  // namespace mocap::client
