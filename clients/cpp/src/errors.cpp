#include "mocap/client/errors.hpp"

#include <utility>

#include "mocap/protocol/wire.hpp"

namespace mocap::client {

namespace {

std::string describe(protocol::ErrorCode code, std::uint32_t request_id, std::uint16_t failed_type,
                     const std::string& text) {
  std::string type_name = "frame";
  if (const auto type = protocol::message_type_from_code(failed_type))
    type_name = std::string(protocol::message_type_name(*type));
  return "server error " + std::string(protocol::error_code_name(code)) + " (" +
         std::to_string(static_cast<unsigned>(code)) + ") for " + type_name + " request " +
         std::to_string(request_id) + ": " + text;
}

}  // namespace

ServerError::ServerError(protocol::ErrorCode code, std::uint32_t request_id,
                         std::uint16_t failed_type, std::string text)
    : std::runtime_error(describe(code, request_id, failed_type, text)),
      code_(code),
      request_id_(request_id),
      failed_type_(failed_type),
      text_(std::move(text)) {}

}  // namespace mocap::client
