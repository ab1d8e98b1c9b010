#pragma once
// JSON form of protocol messages, as used by protocol/vectors/*.json: plain fields named as in
// messages.hpp, enums by name, doubles as numbers ("inf" / "-inf" for infinite DOF limits).
// For tests and tools only (the daemon has no JSON dependency).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "mocap/protocol/messages.hpp"

namespace mocap::protocol {

// The "fields" object of one message body as protocol `version` carries it (a version 1 CLIPS
// has no loop window).
nlohmann::json body_to_json(const Body& body, std::uint16_t version = kProtocolVersion);
// Builds a body of `type` from its "fields" object as protocol `version` carries it (CLIPS
// entries have the loop window from version 2 on, and only then). Throws std::runtime_error (or
// a nlohmann::json exception naming the key) when a field is missing, has the wrong form or is
// not one of `version`.
Body body_from_json(MessageType type, const nlohmann::json& fields,
                    std::uint16_t version = kProtocolVersion);

std::string to_hex(std::span<const std::byte> bytes);
// Throws std::invalid_argument on odd length or a non-hex digit.
std::vector<std::byte> from_hex(std::string_view hex);

}  // namespace mocap::protocol
