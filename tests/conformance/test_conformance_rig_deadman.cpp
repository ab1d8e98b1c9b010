// mocap-conformance's rig_deadman case (SPEC 5.21) against scripted rig servers: it fails on one
// whose rig keeps running after the session that started it closed, passes on one whose rig
// leaves `running`, and skips without --allow-motion (it would move the rig).

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "mocap/protocol/messages.hpp"
#include "scripted_server.hpp"

namespace {

using namespace mocap;
using protocol::Message;
using protocol::RigCommand;
using protocol::RigState;

// A rig-control server; `stops` says whether its rig leaves `running` once a session other than
// the one that started it asks (the handler sees messages, not connections: the first seek after
// a start comes from the watching session, once the controlling one has closed).
struct DeadmanServer {
  bool stops;
  std::atomic<RigState> state{RigState::disarmed};

  std::vector<Message> answer(const Message& m) {
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {{m.request_id,
               protocol::Welcome{1, protocol::kMaxPayloadSize, "scripted", {"rig-control"}}}};
    const auto* control = std::get_if<protocol::RigControl>(&m.body);
    if (control == nullptr) return {};
    switch (control->command) {
      case RigCommand::arm:
        state = RigState::armed;
        break;
      case RigCommand::start:
        state = RigState::running;
        break;
      case RigCommand::seek:
        if (stops && state == RigState::running) state = RigState::fault;
        break;
      case RigCommand::disarm:
        state = RigState::disarmed;
        break;
      default:
        break;
    }
    return {{m.request_id, protocol::RigStatus{control->command, state}}};
  }
};

test::CommandResult run_deadman_case(bool stops, bool allow_motion) {
  DeadmanServer rig{stops};
  test::ScriptedServer server([&](const Message& m) { return rig.answer(m); });
  std::vector<std::string> argv{MOCAP_CONFORMANCE_PATH, "--timeout", "1", "--case", "rig_deadman"};
  if (allow_motion) argv.push_back("--allow-motion");
  argv.push_back(server.address());
  test::CommandResult result = test::run_command(argv);
  EXPECT_EQ(rig.state.load(), RigState::disarmed) << "the case must leave the rig disarmed";
  return result;
}

TEST(ConformanceRigDeadman, FailsWhenTheRigKeepsRunning) {
  const auto result = run_deadman_case(false, true);
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL rig_deadman: the rig was still running"), std::string::npos)
      << result.out;
  EXPECT_NE(result.out.find("SPEC 5.21"), std::string::npos) << result.out;
}

TEST(ConformanceRigDeadman, PassesWhenTheRigLeavesRunning) {
  const auto result = run_deadman_case(true, true);
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("PASS rig_deadman"), std::string::npos) << result.out;
}

TEST(ConformanceRigDeadman, SkipsWithoutAllowMotion) {
  const auto result = run_deadman_case(false, false);
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("SKIP rig_deadman: arms and plays the rig: pass --allow-motion"),
            std::string::npos)
      << result.out;
}

}  // namespace
