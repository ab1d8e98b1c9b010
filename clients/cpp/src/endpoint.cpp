#include "mocap/client/endpoint.hpp"

#include <stdexcept>
#include <string>

namespace mocap::client {

// The rules and their error texts live in mocap::net, shared with mocapd and the other clients;
// a client adds the role (no port 0) and the quoted text in front of the problem.
Endpoint parse_endpoint(std::string_view text) {
  try {
    return net::parse_endpoint(text, net::Role::connect);
  } catch (const net::EndpointError& error) {
    throw std::invalid_argument("server address '" + std::string(text) + "': " + error.what());
  }
}

}  // namespace mocap::client
