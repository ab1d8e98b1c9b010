#include "mocap/client/endpoint.hpp"

#include <stdexcept>

#include "mocap/net/endpoint.hpp"

namespace mocap::client {

// The rules and their error texts live in mocap::net, shared with mocapd and the other clients;
// this header's type mirrors net::Endpoint because an installed header cannot include it.

std::string Endpoint::to_string() const { return net::from_mirror(*this).to_string(); }

Endpoint parse_endpoint(std::string_view text) {
  try {
    return net::to_mirror<Endpoint>(net::parse_endpoint(text, net::Role::connect));
  } catch (const net::EndpointError& error) {
    throw std::invalid_argument("server address '" + std::string(text) + "': " + error.what());
  }
}

}  // namespace mocap::client
