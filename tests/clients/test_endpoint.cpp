#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mocap/client/endpoint.hpp"

namespace mocap::client {
namespace {

TEST(Endpoint, ParsesHostAndPort) {
  const Endpoint endpoint = parse_endpoint("127.0.0.1:47800");
  EXPECT_EQ(endpoint.kind, Endpoint::Kind::tcp);
  EXPECT_EQ(endpoint.host, "127.0.0.1");
  EXPECT_EQ(endpoint.port, 47800);
  EXPECT_EQ(endpoint.to_string(), "127.0.0.1:47800");
  EXPECT_EQ(parse_endpoint("localhost:1").host, "localhost");
}

TEST(Endpoint, ParsesBracketedIpv6) {
  const Endpoint endpoint = parse_endpoint("[::1]:9000");
  EXPECT_EQ(endpoint.kind, Endpoint::Kind::tcp);
  EXPECT_EQ(endpoint.host, "::1");
  EXPECT_EQ(endpoint.port, 9000);
  EXPECT_EQ(endpoint.to_string(), "[::1]:9000");
}

TEST(Endpoint, ParsesUnixPath) {
  const Endpoint endpoint = parse_endpoint("unix:/run/mocapd.sock");
  EXPECT_EQ(endpoint.kind, Endpoint::Kind::unix_socket);
  EXPECT_EQ(endpoint.path, "/run/mocapd.sock");
  EXPECT_EQ(endpoint.to_string(), "unix:/run/mocapd.sock");
}

void expect_rejected(const std::string& text, const std::string& fragment) {
  try {
    parse_endpoint(text);
    FAIL() << "accepted '" << text << "'";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos)
        << "for '" << text << "': " << error.what();
    EXPECT_NE(std::string(error.what()).find("'" + text + "'"), std::string::npos);
  }
}

TEST(Endpoint, RejectsBadAddressesNamingTheProblem) {
  expect_rejected("localhost", "missing ':port'");
  expect_rejected("host:", "port ''");
  expect_rejected("host:0", "1..65535");
  expect_rejected("host:65536", "1..65535");
  expect_rejected("host:80x", "port '80x'");
  expect_rejected(":80", "empty host");
  expect_rejected("::1:80", "brackets");
  expect_rejected("[::1", "']'");
  expect_rejected("[::1]80", "':port'");
  expect_rejected("unix:", "empty socket path");
}

}  // namespace
}  // namespace mocap::client
