// client::parse_endpoint: net::parse_endpoint for a server to connect to (tests/common/net
// covers every form and rejection). What the client adds is checked here: the connect role
// (no port 0) and the quoted address in front of each problem.

#include <stdexcept>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>

#include "mocap/client/endpoint.hpp"

namespace mocap::client {
namespace {

// One type: what a client parses is what mocap::net connects to.
static_assert(std::is_same_v<Endpoint, net::Endpoint>);

TEST(Endpoint, ParsesAServerAddressInEachForm) {
  EXPECT_EQ(parse_endpoint(kDefaultServer),
            (Endpoint{Endpoint::Kind::tcp, "127.0.0.1", 47800, {}}));
  const Endpoint v6 = parse_endpoint("[::1]:9000");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.to_string(), "[::1]:9000");
  const Endpoint local = parse_endpoint("unix:/run/mocapd.sock");
  EXPECT_EQ(local.kind, Endpoint::Kind::unix_socket);
  EXPECT_EQ(local.path, "/run/mocapd.sock");
}

std::string rejection(const std::string& text) {
  try {
    return "accepted as " + parse_endpoint(text).to_string();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
}

TEST(Endpoint, RejectsBadAddressesQuotingThem) {
  const std::string hint = " (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)";
  EXPECT_EQ(rejection("localhost"), "server address 'localhost': missing ':port'" + hint);
  // A listener may ask for port 0; a client cannot connect to it.
  EXPECT_EQ(rejection("host:0"),
            "server address 'host:0': port '0' is not a number in 1..65535" + hint);
  EXPECT_EQ(rejection("::1:80"), "server address '::1:80': an IPv6 address needs brackets" + hint);
  EXPECT_EQ(rejection("[::1]80"), "server address '[::1]80': missing ':port' after ']'" + hint);
  EXPECT_EQ(rejection("unix:"), "server address 'unix:': empty socket path" + hint);
}

}  // namespace
}  // namespace mocap::client
