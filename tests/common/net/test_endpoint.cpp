// net::parse_endpoint, the one parser behind mocapd's listen addresses and every client's server
// address: each accepted form, each rejection with its exact text, and the choices where the
// daemon's and the clients' parsers used to differ (port 0, empty bracketed host, unbracketed
// IPv6, unix path length).

#include <cstdint>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mocap/net/endpoint.hpp"

namespace mocap::net {
namespace {

constexpr Role kBothRoles[] = {Role::connect, Role::listen};

std::string role_name(Role role) { return role == Role::listen ? "listen" : "connect"; }

Endpoint tcp(std::string host, std::uint16_t port) {
  return Endpoint{Endpoint::Kind::tcp, std::move(host), port, {}};
}

Endpoint unix_socket(std::string path) {
  return Endpoint{Endpoint::Kind::unix_socket, {}, 0, std::move(path)};
}

TEST(EndpointParse, AcceptsEveryFormInBothRoles) {
  const std::string longest_path = "/" + std::string(kMaxUnixPathBytes - 1, 'p');
  const struct {
    std::string text;
    Endpoint expected;
  } cases[] = {
      {"127.0.0.1:47800", tcp("127.0.0.1", 47800)},
      {"localhost:1", tcp("localhost", 1)},
      {"mocap.example:65535", tcp("mocap.example", 65535)},
      {"[::1]:9000", tcp("::1", 9000)},
      {"[fe80::1%eth0]:80", tcp("fe80::1%eth0", 80)},
      {"[127.0.0.1]:80", tcp("127.0.0.1", 80)},
      {"host:080", tcp("host", 80)},
      {"unix:/run/mocapd.sock", unix_socket("/run/mocapd.sock")},
      {"unix:relative.sock", unix_socket("relative.sock")},
      {"unix:" + longest_path, unix_socket(longest_path)},
  };
  for (const Role role : kBothRoles)
    for (const auto& c : cases)
      EXPECT_EQ(parse_endpoint(c.text, role), c.expected) << c.text << " as " << role_name(role);
}

TEST(EndpointParse, TlsFormsAreTcpWithTls) {
  for (const Role role : kBothRoles) {
    Endpoint v4 = tcp("127.0.0.1", 47800);
    v4.tls = true;
    Endpoint v6 = tcp("::1", 9000);
    v6.tls = true;
    EXPECT_EQ(parse_endpoint("tls://127.0.0.1:47800", role), v4) << role_name(role);
    EXPECT_EQ(parse_endpoint("tls://[::1]:9000", role), v6) << role_name(role);
    EXPECT_EQ(v4.to_string(), "tls://127.0.0.1:47800");
    EXPECT_EQ(v6.to_string(), "tls://[::1]:9000");
    EXPECT_FALSE(parse_endpoint("127.0.0.1:47800", role).tls);
    try {
      parse_endpoint("tls://unix:/run/mocapd.sock", role);
      FAIL() << "TLS over a unix socket was accepted";
    } catch (const EndpointError& error) {
      EXPECT_STREQ(error.what(),
                   "TLS runs over TCP only, not a unix socket (expected HOST:PORT, [IPV6]:PORT or "
                   "unix:/PATH)");
    }
    EXPECT_THROW(parse_endpoint("tls://", role), EndpointError);
    EXPECT_THROW(parse_endpoint("tls://host", role), EndpointError);
  }
}

TEST(EndpointParse, PortZeroOnlyForAListener) {
  // A listener on port 0 gets a free port from the kernel; nothing can be reached at port 0.
  EXPECT_EQ(parse_endpoint("127.0.0.1:0", Role::listen), tcp("127.0.0.1", 0));
  EXPECT_EQ(parse_endpoint("[::1]:0", Role::listen), tcp("::1", 0));
  try {
    parse_endpoint("127.0.0.1:0", Role::connect);
    FAIL() << "a client accepted port 0";
  } catch (const EndpointError& error) {
    EXPECT_STREQ(error.what(),
                 "port '0' is not a number in 1..65535 (expected HOST:PORT, [IPV6]:PORT or "
                 "unix:/PATH)");
  }
}

std::string rejection(const std::string& text, Role role) {
  try {
    const Endpoint accepted = parse_endpoint(text, role);
    return "accepted as " + accepted.to_string();
  } catch (const EndpointError& error) {
    return error.what();
  }
}

TEST(EndpointParse, RejectsEachProblemWithItsText) {
  const std::string hint = " (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)";
  const struct {
    std::string text;
    std::string problem;  // %R: the lowest port of the role
  } cases[] = {
      {"", "missing ':port'"},
      {"localhost", "missing ':port'"},
      {"host:", "port '' is not a number in %R..65535"},
      {"host:65536", "port '65536' is not a number in %R..65535"},
      {"host:4294967296", "port '4294967296' is not a number in %R..65535"},
      {"host:80x", "port '80x' is not a number in %R..65535"},
      {"host:+80", "port '+80' is not a number in %R..65535"},
      {"host:-1", "port '-1' is not a number in %R..65535"},
      {"host: 80", "port ' 80' is not a number in %R..65535"},
      {":80", "empty host"},
      // The daemon used to take "[]:80" and fail later resolving "": rejected as an empty host.
      {"[]:80", "empty host"},
      // The daemon used to read "::1:80" as ::1 port 80; the clients refused it as ambiguous.
      {"::1:80", "an IPv6 address needs brackets"},
      {"[::1", "missing ']' after the IPv6 address"},
      {"[::1]", "missing ':port' after ']'"},
      {"[::1]80", "missing ':port' after ']'"},
      {"[::1]:", "port '' is not a number in %R..65535"},
      {"unix:", "empty socket path"},
      // The clients used to find this out only when connecting; a listener could never bind it.
      {"unix:/" + std::string(kMaxUnixPathBytes, 'p'), "unix socket path longer than 107 bytes"},
  };
  for (const Role role : kBothRoles) {
    for (const auto& c : cases) {
      std::string expected = c.problem;
      if (const std::size_t at = expected.find("%R"); at != std::string::npos)
        expected.replace(at, 2, role == Role::listen ? "0" : "1");
      EXPECT_EQ(rejection(c.text, role), expected + hint)
          << "'" << c.text << "' as " << role_name(role);
    }
  }
}

TEST(EndpointParse, ErrorIsAnInvalidArgument) {
  EXPECT_THROW(parse_endpoint("localhost", Role::connect), std::invalid_argument);
}

TEST(EndpointText, RoundTripsThroughTheParser) {
  const Endpoint endpoints[] = {tcp("127.0.0.1", 47800), tcp("::1", 1), tcp("localhost", 65535),
                                unix_socket("/run/mocapd.sock")};
  for (const Endpoint& endpoint : endpoints)
    EXPECT_EQ(parse_endpoint(endpoint.to_string(), Role::connect), endpoint)
        << endpoint.to_string();
  EXPECT_EQ(tcp("::1", 9000).to_string(), "[::1]:9000");
  EXPECT_EQ(tcp("127.0.0.1", 0).to_string(), "127.0.0.1:0");
  EXPECT_EQ(unix_socket("/tmp/m.sock").to_string(), "unix:/tmp/m.sock");
}

}  // namespace
}  // namespace mocap::net
