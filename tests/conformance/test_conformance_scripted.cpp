// mocap-conformance against scripted servers: one that keeps the rules a case checks (the case
// passes) and ones that break them on purpose (the case fails, exit status 1).

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "mocap/protocol/messages.hpp"
#include "scripted_server.hpp"

namespace {

using namespace mocap;
using protocol::Message;
using test::ScriptedServer;

Message welcome(std::uint32_t id, std::uint16_t version = protocol::kProtocolVersion) {
  return {id, protocol::Welcome{version, protocol::kMaxPayloadSize, "scripted", {"time"}}};
}

test::CommandResult run_suite(const ScriptedServer& server, const std::string& cases) {
  return test::run_command(
      {MOCAP_CONFORMANCE_PATH, "--timeout", "2", "--case", cases, server.address()});
}

// A minimal correct server for HELLO, LIST_CLIPS and TIME.
struct HonestServer {
  std::atomic<std::uint64_t> clock{1'000'000};

  std::vector<Message> answer(const Message& message) {
    if (const auto* hello = std::get_if<protocol::Hello>(&message.body)) {
      for (const std::uint16_t version : hello->versions)
        if (version == protocol::kProtocolVersion) return {welcome(message.request_id)};
      return {{message.request_id, protocol::Error{protocol::ErrorCode::unsupported_version, 1,
                                                   "server speaks versions 2"}}};
    }
    if (std::holds_alternative<protocol::ListClips>(message.body))
      return {{message.request_id, protocol::Clips{}}};
    if (const auto* time = std::get_if<protocol::TimeRequest>(&message.body)) {
      const std::uint64_t t1 = clock += 1000;
      const std::uint64_t t2 = clock += 1000;
      return {{message.request_id, protocol::TimeReply{time->client_send_ns, t1, t2}}};
    }
    return {};
  }
};

TEST(ConformanceScripted, PassesOnAServerThatKeepsTheRules) {
  HonestServer honest;
  ScriptedServer server([&](const Message& m) { return honest.answer(m); });
  const auto result = run_suite(server, "time_monotonic,many_frames_one_write");
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("PASS time_monotonic"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("2 passed, 0 failed"), std::string::npos) << result.out;
}

TEST(ConformanceScripted, RepliesOutOfOrderAreFine) {
  // Answers in reverse order in groups of ten: SPEC 2.1 allows any order.
  HonestServer honest;
  std::vector<Message> held;
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body)) return honest.answer(m);
    for (Message& reply : honest.answer(m)) held.push_back(std::move(reply));
    if (held.size() < 10) return {};
    std::vector<Message> out(held.rbegin(), held.rend());
    held.clear();
    return out;
  });
  const auto result = run_suite(server, "many_frames_one_write");
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
}

TEST(ConformanceScripted, FailsOnAWrongWelcomeVersion) {
  ScriptedServer server([](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {welcome(m.request_id, protocol::kProtocolVersion + 1)};
    return {};
  });
  const auto result = run_suite(server, "handshake");
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL handshake: "), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("0 passed, 1 failed"), std::string::npos) << result.out;
}

TEST(ConformanceScripted, FailsWhenAnUnspokenVersionIsAccepted) {
  ScriptedServer server([](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body)) return {welcome(m.request_id)};
    return {};
  });
  const auto result = run_suite(server, "version_mismatch");
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL version_mismatch: "), std::string::npos) << result.out;
}

TEST(ConformanceScripted, FailsWhenARequestIsAnsweredTwice) {
  HonestServer honest;
  ScriptedServer server([&](const Message& m) {
    std::vector<Message> replies = honest.answer(m);
    if (std::holds_alternative<protocol::ListClips>(m.body)) replies.push_back(replies.front());
    return replies;
  });
  const auto result = run_suite(server, "many_frames_one_write");
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL many_frames_one_write: "), std::string::npos) << result.out;
}

TEST(ConformanceScripted, FailsWhenTheServerClockGoesBackwards) {
  std::atomic<std::uint64_t> clock{1'000'000'000};
  HonestServer honest;
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (const auto* time = std::get_if<protocol::TimeRequest>(&m.body)) {
      const std::uint64_t t = clock -= 1000;
      return {{m.request_id, protocol::TimeReply{time->client_send_ns, t, t + 10}}};
    }
    return honest.answer(m);
  });
  const auto result = run_suite(server, "time_monotonic");
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL time_monotonic: server clock went backwards"), std::string::npos)
      << result.out;
}

// A two-bone clip whose world poses ignore the bone lengths: every tip at the origin.
std::vector<Message> flat_pose_server(const Message& m) {
  using protocol::PoseKind;
  if (std::holds_alternative<protocol::Hello>(m.body))
    return {{m.request_id,
             protocol::Welcome{
                 protocol::kProtocolVersion, protocol::kMaxPayloadSize, "scripted", {"query"}}}};
  if (std::holds_alternative<protocol::ListClips>(m.body)) {
    protocol::ClipInfo clip;
    clip.name = "flat";
    clip.duration_s = 0.2;
    clip.fps = 10.0;
    clip.frame_count = 3;
    return {{m.request_id, protocol::Clips{{clip}}}};
  }
  if (std::holds_alternative<protocol::GetSkeleton>(m.body)) {
    protocol::Skeleton skeleton;
    skeleton.clip = "flat";
    skeleton.name = "two";
    protocol::Bone root;
    root.name = "root";
    root.dofs = {protocol::Dof::tx, protocol::Dof::ty, protocol::Dof::tz,
                 protocol::Dof::rx, protocol::Dof::ry, protocol::Dof::rz};
    protocol::Bone arm;
    arm.name = "arm";
    arm.parent = 0;
    arm.direction = {0, 1, 0};
    arm.length = 2;
    arm.dofs = {protocol::Dof::rx};
    skeleton.bones = {root, arm};
    return {{m.request_id, skeleton}};
  }
  if (const auto* query = std::get_if<protocol::Query>(&m.body)) {
    const std::size_t per = query->kind == PoseKind::dof_values          ? 0
                            : query->kind == PoseKind::local_quaternions ? 4
                            : query->kind == PoseKind::world_transforms  ? 7
                                                                         : 3;
    protocol::Poses poses;
    poses.layout.kind = query->kind;
    poses.layout.bones = {0, 1};
    poses.layout.values_per_bone = {static_cast<std::uint8_t>(per == 0 ? 6 : per),
                                    static_cast<std::uint8_t>(per == 0 ? 1 : per)};
    poses.clip_times = query->times;
    for (std::size_t t = 0; t < query->times.size(); ++t)
      for (std::size_t b = 0; b < 2; ++b)
        for (std::size_t v = 0; v < poses.layout.values_per_bone[b]; ++v)
          poses.values.push_back(per >= 4 && v == 3 ? 1.0 : 0.0);  // identity rotations
    return {{m.request_id, poses}};
  }
  return {};
}

TEST(ConformanceScripted, FailsWhenWorldPosesDisagreeWithForwardKinematics) {
  ScriptedServer server(flat_pose_server);
  const auto result = run_suite(server, "query_fk");
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL query_fk: raw t=0.000000 bone arm: world_tips vs FK"),
            std::string::npos)
      << result.out;
}

// A rig-playback server with one clip ("walk", no loop) that its rig can play; `Flaw` says which
// rule of SPEC 5.23 it breaks.
enum class Flaw { none, accepts_unknown_clip, unnamed_field, state_changes, loop_without_loop };

struct RigServer {
  Flaw flaw;
  bool armed = false;  // state_changes: every select flips the reported state

  std::vector<Message> answer(const Message& m) {
    using protocol::ErrorCode;
    using protocol::RigState;
    const std::uint16_t type = static_cast<std::uint16_t>(protocol::MessageType::rig_playback);
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {{m.request_id, protocol::Welcome{protocol::kProtocolVersion,
                                               protocol::kMaxPayloadSize,
                                               "scripted",
                                               {"rig-playback"}}}};
    if (std::holds_alternative<protocol::ListClips>(m.body)) {
      protocol::ClipInfo clip;
      clip.name = "walk";
      clip.duration_s = 1.0;
      clip.fps = 120.0;
      clip.frame_count = 121;
      return {{m.request_id, protocol::Clips{{clip}}}};
    }
    if (std::holds_alternative<protocol::StatsRequest>(m.body))
      return {{m.request_id, protocol::StatsReply{}}};
    if (const auto* time = std::get_if<protocol::TimeRequest>(&m.body))
      return {{m.request_id, protocol::TimeReply{time->client_send_ns, 1000, 2000}}};
    const auto* playback = std::get_if<protocol::RigPlayback>(&m.body);
    if (playback == nullptr) return {};
    const auto refuse = [&](ErrorCode code, const std::string& text) -> std::vector<Message> {
      return {{m.request_id, protocol::Error{code, type, text}}};
    };
    if (playback->clip != "walk" && flaw != Flaw::accepts_unknown_clip)
      return refuse(ErrorCode::unknown_clip,
                    flaw == Flaw::unnamed_field
                        ? "no such clip"
                        : "RIG_PLAYBACK.clip: no clip named " + playback->clip);
    if (playback->mode == protocol::QueryMode::loop && flaw != Flaw::loop_without_loop)
      return refuse(ErrorCode::unsupported, "RIG_PLAYBACK.mode: walk has no loop");
    if (playback->speed > 100.0)
      return refuse(ErrorCode::invalid_argument, "RIG_PLAYBACK.speed: must be in (0, 100]");
    if (flaw == Flaw::state_changes) armed = !armed;
    return {{m.request_id, protocol::RigStatus{protocol::RigCommand::select,
                                               armed ? RigState::armed : RigState::disarmed}}};
  }
};

test::CommandResult run_rig_suite(Flaw flaw, const std::string& cases) {
  RigServer rig{flaw};
  ScriptedServer server([&](const Message& m) { return rig.answer(m); });
  return run_suite(server, cases);
}

TEST(ConformanceScripted, RigPlaybackSkipsWithoutTheCapability) {
  HonestServer honest;
  ScriptedServer server([&](const Message& m) { return honest.answer(m); });
  const auto result = run_suite(server, "rig_playback,rig_playback_fields");
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("SKIP rig_playback: the server does not offer capability rig-playback"),
            std::string::npos)
      << result.out;
  EXPECT_NE(result.out.find("SKIP rig_playback_fields: the server does not offer capability"),
            std::string::npos)
      << result.out;
  EXPECT_NE(result.out.find("0 passed, 0 failed (2 skipped)"), std::string::npos) << result.out;
}

TEST(ConformanceScripted, RigPlaybackPassesOnAServerThatKeepsTheRules) {
  const auto result = run_rig_suite(Flaw::none, "rig_playback");
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("PASS rig_playback"), std::string::npos) << result.out;
}

// Each flaw makes its case fail with the reason SPEC 5.23 gives.
TEST(ConformanceScripted, FailsWhenRigPlaybackBreaksTheRules) {
  const struct {
    Flaw flaw;
    const char* cases;
    const char* expected;
  } flaws[] = {
      {Flaw::accepts_unknown_clip, "rig_playback_fields",
       "FAIL rig_playback_fields: RIG_PLAYBACK of a clip the server does not list (SPEC 5.23): "
       "expected ERROR unknown_clip"},
      {Flaw::unnamed_field, "rig_playback_fields",
       "ERROR.text \"no such clip\" does not name \"RIG_PLAYBACK.clip\""},
      {Flaw::state_changes, "rig_playback", "selecting does not change it"},
      {Flaw::loop_without_loop, "rig_playback",
       "on a clip without a loop (SPEC 5.23): expected ERROR unsupported"},
  };
  for (const auto& [flaw, cases, expected] : flaws) {
    SCOPED_TRACE(expected);
    const auto result = run_rig_suite(flaw, cases);
    EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
    EXPECT_NE(result.out.find(expected), std::string::npos) << result.out;
  }
}

TEST(ConformanceScripted, UsageErrorsExitTwo) {
  EXPECT_EQ(test::run_command({MOCAP_CONFORMANCE_PATH}).exit_code, 2);
  EXPECT_EQ(test::run_command({MOCAP_CONFORMANCE_PATH, "--case", "no_such_case", "127.0.0.1:1"})
                .exit_code,
            2);
  EXPECT_EQ(test::run_command({MOCAP_CONFORMANCE_PATH, "--timeout", "-1", "127.0.0.1:1"}).exit_code,
            2);
  const auto help = test::run_command({MOCAP_CONFORMANCE_PATH, "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("usage: mocap-conformance"), std::string::npos);
  const auto list = test::run_command({MOCAP_CONFORMANCE_PATH, "--list"});
  EXPECT_EQ(list.exit_code, 0);
  EXPECT_NE(list.out.find("slow_consumer"), std::string::npos);
}

TEST(ConformanceScripted, UnreachableServerFailsEveryCase) {
  // Port 1 on loopback: nothing listens there, so the case fails instead of hanging.
  const auto result = test::run_command(
      {MOCAP_CONFORMANCE_PATH, "--timeout", "1", "--case", "handshake", "127.0.0.1:1"});
  EXPECT_EQ(result.exit_code, 1) << result.out << result.err;
  EXPECT_NE(result.out.find("FAIL handshake: cannot connect"), std::string::npos) << result.out;
}

}  // namespace
