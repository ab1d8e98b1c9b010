#pragma once
// Failures a client reports. Every one is a std::runtime_error whose what() says what and where;
// the subclasses let callers tell server refusals from transport trouble.

#include <cstdint>
#include <stdexcept>
#include <string>

#include "mocap/protocol/wire.hpp"

namespace mocap::client {

// The connection could not be made, broke, or timed out.
class ConnectionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The server sent bytes that are not valid protocol, or a reply that does not fit the request.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The server did not offer the capability a call needs (WELCOME capabilities), so the client
// refuses to send the request (SPEC section 5.2).
class CapabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The server answered a request with ERROR.
class ServerError : public std::runtime_error {
 public:
  ServerError(protocol::ErrorCode code, std::uint32_t request_id, std::uint16_t failed_type,
              std::string text);

  protocol::ErrorCode code() const noexcept { return code_; }
  std::uint32_t request_id() const noexcept { return request_id_; }
  std::uint16_t failed_type() const noexcept { return failed_type_; }
  const std::string& text() const noexcept { return text_; }

 private:
  protocol::ErrorCode code_;
  std::uint32_t request_id_;
  std::uint16_t failed_type_;
  std::string text_;
};

}  // namespace mocap::client
