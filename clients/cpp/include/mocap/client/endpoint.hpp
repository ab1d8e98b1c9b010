#pragma once
// Where a mocapd listens: "host:port", "[ipv6]:port" or "unix:/path/to/socket", in the syntax of
// mocapd's listen addresses (one parser serves both; only a listener may name port 0).

#include <cstdint>
#include <string>
#include <string_view>

namespace mocap::client {

struct Endpoint {
  enum class Kind : std::uint8_t { tcp, unix_socket };
  Kind kind = Kind::tcp;
  std::string host;  // tcp: name or address literal, without IPv6 brackets
  std::uint16_t port = 0;
  std::string path;  // unix_socket

  // The text parse_endpoint accepts ("[::1]:47800", "unix:/run/mocapd.sock").
  std::string to_string() const;
  bool operator==(const Endpoint&) const = default;
};

inline constexpr std::string_view kDefaultServer = "127.0.0.1:47800";

// Throws std::invalid_argument naming the problem ("server address '[::1]': missing ':port'
// after ']' (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)"). The port is 1..65535, an IPv6
// host needs brackets, a unix socket path is 1..107 bytes.
Endpoint parse_endpoint(std::string_view text);

}  // namespace mocap::client
