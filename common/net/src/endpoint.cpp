#include "mocap/net/endpoint.hpp"

#include <sys/un.h>

#include <charconv>
#include <system_error>

namespace mocap::net {

namespace {

static_assert(kMaxUnixPathBytes + 1 == sizeof(sockaddr_un::sun_path));

constexpr std::string_view kUnixPrefix = "unix:";
constexpr std::string_view kTlsPrefix = "tls://";

[[noreturn]] void reject(const std::string& why) {
  throw EndpointError(why + " (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)");
}

std::uint16_t parse_port(std::string_view port, Role role) {
  const unsigned lowest = role == Role::listen ? 0 : 1;
  unsigned value = 0;
  const char* end = port.data() + port.size();
  const auto [ptr, ec] = std::from_chars(port.data(), end, value);
  if (port.empty() || ec != std::errc{} || ptr != end || value < lowest || value > 65535)
    reject("port '" + std::string(port) + "' is not a number in " + std::to_string(lowest) +
           "..65535");
  return static_cast<std::uint16_t>(value);
}

Endpoint parse_unix(std::string_view path) {
  if (path.empty()) reject("empty socket path");
  if (path.size() > kMaxUnixPathBytes)
    reject("unix socket path longer than " + std::to_string(kMaxUnixPathBytes) + " bytes");
  return Endpoint{Endpoint::Kind::unix_socket, {}, 0, std::string(path)};
}

}  // namespace

std::string Endpoint::to_string() const {
  if (kind == Kind::unix_socket) return std::string(kUnixPrefix) + path;
  const bool bracket = host.find(':') != std::string::npos;
  return (tls ? std::string(kTlsPrefix) : std::string()) + (bracket ? "[" + host + "]" : host) +
         ":" + std::to_string(port);
}

Endpoint parse_endpoint(std::string_view text, Role role) {
  if (text.starts_with(kTlsPrefix)) {
    const std::string_view address = text.substr(kTlsPrefix.size());
    if (address.starts_with(kUnixPrefix)) reject("TLS runs over TCP only, not a unix socket");
    Endpoint endpoint = parse_endpoint(address, role);
    endpoint.tls = true;
    return endpoint;
  }
  if (text.starts_with(kUnixPrefix)) return parse_unix(text.substr(kUnixPrefix.size()));
  Endpoint endpoint;
  std::string_view port;
  if (text.starts_with('[')) {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos) reject("missing ']' after the IPv6 address");
    endpoint.host = std::string(text.substr(1, close - 1));
    const std::string_view rest = text.substr(close + 1);
    if (!rest.starts_with(':')) reject("missing ':port' after ']'");
    port = rest.substr(1);
  } else {
    // "::1:80" is ambiguous (the address ::1:80 without a port, or ::1 port 80): brackets decide.
    const std::size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) reject("missing ':port'");
    endpoint.host = std::string(text.substr(0, colon));
    if (endpoint.host.find(':') != std::string::npos) reject("an IPv6 address needs brackets");
    port = text.substr(colon + 1);
  }
  if (endpoint.host.empty()) reject("empty host");
  endpoint.port = parse_port(port, role);
  return endpoint;
}

}  // namespace mocap::net
