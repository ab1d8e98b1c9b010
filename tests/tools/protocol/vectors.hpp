#pragma once
// The documents stored in protocol/vectors/: built here so the generator writes them and the
// tests can check that the committed files are current.
//
// messages.json: {"protocol_version": 1, "vectors": [{"name", "type", "type_code",
//                 "request_id", "hex", "fields"}...]}
// negative.json: {"protocol_version": 1, "vectors": [{"name", "description", "hex",
//                 "expect": {"status", "error", "code", "recoverable", "consumed", "field"}}...]}

#include <nlohmann/json.hpp>

namespace mocap::protocol {

nlohmann::json make_message_vectors();
nlohmann::json make_negative_vectors();

}  // namespace mocap::protocol
