#pragma once
// One more client of a rig-driving mocapd (besides RigDaemonTest's own): handshake, RIG_CONTROL
// with the fixture's token, STATS as a key -> text map. The deadman tests use one as the client
// that controls the rig and then goes away.

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <string>

#include "rig_daemon_fixture.hpp"

namespace mocap::test {

// A session on `endpoint`, with the requests the tests need.
class RigSession {
 public:
  explicit RigSession(const std::string& endpoint) : client_(endpoint) { client_.handshake(); }

  protocol::Message call(protocol::Body body) {
    const std::uint32_t id = next_id_++;
    client_.send(id, std::move(body));
    return client_.expect_reply(id, std::chrono::seconds(5));
  }
  // The state RIG_STATUS reports (a test failure and `fault` when refused).
  protocol::RigState control(protocol::RigCommand command, double seek_time = 0.0) {
    const protocol::Message reply = call(protocol::RigControl{kRigToken, command, seek_time});
    const auto* status = std::get_if<protocol::RigStatus>(&reply.body);
    EXPECT_NE(status, nullptr) << protocol::rig_command_name(command) << " refused";
    return status ? status->state : protocol::RigState::fault;
  }
  std::map<std::string, std::string> stats() {
    return stats_text(std::get<protocol::StatsReply>(call(protocol::StatsRequest{}).body));
  }

 private:
  Client client_;
  std::uint32_t next_id_ = 10;
};

}  // namespace mocap::test
