#pragma once
// The one spelling of a socket address, shared by mocapd's listen addresses and every client's
// server address: "HOST:PORT" (IPv4 or a host name), "[IPV6]:PORT" or "unix:/path/to/socket",
// and "tls://HOST:PORT" / "tls://[IPV6]:PORT" for TCP with TLS around the protocol (SPEC.md
// section 1.1).

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace mocap::net {

struct Endpoint {
  enum class Kind : std::uint8_t { tcp, unix_socket };
  Kind kind = Kind::tcp;
  std::string host;  // tcp: name or address literal, without IPv6 brackets
  std::uint16_t port = 0;
  std::string path;  // unix_socket
  bool tls = false;  // tcp only: TLS around the protocol ("tls://" in the text)

  // The text parse_endpoint accepts: "[::1]:47800" (brackets when the host holds a ':'),
  // "unix:/run/mocapd.sock", "tls://mocap.example:47800".
  std::string to_string() const;
  bool operator==(const Endpoint&) const = default;
};

// What an address is for. A listener may ask for port 0 (the kernel picks a free one); a client
// cannot connect to port 0.
enum class Role : std::uint8_t { connect, listen };

// sockaddr_un::sun_path holds 108 bytes including the terminating NUL.
inline constexpr std::size_t kMaxUnixPathBytes = 107;

// The problem with an address text, followed by the forms that are accepted, e.g.
// "missing ':port' (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)". It does not repeat the text:
// each program quotes it in its own way ("server address '...'", a config file location).
class EndpointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Throws EndpointError. The port is decimal, 1..65535 (0..65535 for Role::listen); an IPv6 host
// needs brackets; a unix path is at most kMaxUnixPathBytes bytes; "tls://" takes a TCP address
// only (a Unix socket never leaves the machine).
Endpoint parse_endpoint(std::string_view text, Role role);

}  // namespace mocap::net
