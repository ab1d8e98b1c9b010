#pragma once
// One or more example messages of every type: the source of protocol/vectors/messages.json
// and of the round-trip tests.

#include <string>
#include <vector>

#include "mocap/protocol/messages.hpp"

namespace mocap::protocol {

struct NamedMessage {
  std::string name;  // vector name, e.g. "hello" or "pose_velocities"
  Message message;
  std::uint16_t version = kProtocolVersion;  // the layout it is encoded in
};

// Every message type appears at least once; small enough to read as hex.
std::vector<NamedMessage> sample_messages();

}  // namespace mocap::protocol
