#pragma once
// Where a mocapd listens: "host:port", "[ipv6]:port", "unix:/path/to/socket", or
// "tls://host:port" for TLS (ClientOptions::tls says how to check the server). The type is
// mocap::net::Endpoint, the one spelling shared with mocapd's listen addresses; only a listener
// may name port 0.

#include <string_view>

#include "mocap/net/endpoint.hpp"

namespace mocap::client {

using net::Endpoint;

inline constexpr std::string_view kDefaultServer = "127.0.0.1:47800";

// Throws std::invalid_argument naming the problem ("server address '[::1]': missing ':port'
// after ']' (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)"). The port is 1..65535, an IPv6
// host needs brackets, a unix socket path is 1..107 bytes.
Endpoint parse_endpoint(std::string_view text);

}  // namespace mocap::client
