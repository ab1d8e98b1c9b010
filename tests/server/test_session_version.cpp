// The real mocapd decodes a client's frames after HELLO in the layouts of the negotiated version
// (SPEC.md 7), as it encodes its answers: CLIPS, the one message whose layout differs, sent by a
// client is refused unexpected_message when it is in the session's layout and malformed_payload
// when it is in the other one.

#include <gtest/gtest.h>

#include <memory>

#include "daemon_harness.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;

class SessionVersion : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{"--listen", "127.0.0.1:0"});
  }
  static void TearDownTestSuite() { daemon_.reset(); }

  // A one-entry CLIPS, with a loop window, framed in `version`'s layout.
  static std::vector<std::byte> clips_frame(std::uint32_t request_id, std::uint16_t version) {
    protocol::ClipInfo clip;
    clip.name = "walk";
    clip.duration_s = 1.0;
    clip.fps = 120.0;
    clip.frame_count = 121;
    clip.loop = protocol::LoopInfo{true, 1.0, {0.0, 0.0, 1.0}, 0.0, 1, 120, 0.0};
    std::vector<std::byte> frame;
    protocol::encode(protocol::Message{request_id, protocol::Clips{{clip}}}, frame, version);
    return frame;
  }

  // The ERROR a session of `session_version` answers a CLIPS in `clips_version`'s layout with.
  static protocol::Error refusal(std::uint16_t session_version, std::uint16_t clips_version) {
    Client client(daemon_->endpoints().at(0));
    EXPECT_EQ(client.handshake(session_version).version, session_version);
    client.send_bytes(clips_frame(7, clips_version));
    const protocol::Message reply = client.expect_reply(7);
    EXPECT_TRUE(std::holds_alternative<protocol::Error>(reply.body));
    // The session goes on after either refusal.
    client.send(8, protocol::ListClips{});
    EXPECT_TRUE(std::holds_alternative<protocol::Clips>(client.expect_reply(8).body));
    if (const auto* error = std::get_if<protocol::Error>(&reply.body)) return *error;
    return {};
  }

  static std::unique_ptr<DaemonProcess> daemon_;
};
std::unique_ptr<DaemonProcess> SessionVersion::daemon_;

TEST_F(SessionVersion, ClientFramesDecodeInTheNegotiatedVersion) {
  for (const std::uint16_t version : {std::uint16_t{1}, protocol::kProtocolVersion}) {
    SCOPED_TRACE(version);
    const protocol::Error error = refusal(version, version);
    EXPECT_EQ(error.code, ErrorCode::unexpected_message) << error.text;
    EXPECT_NE(error.text.find("CLIPS is sent by the server"), std::string::npos) << error.text;
  }
}

TEST_F(SessionVersion, ClientFramesInAnotherVersionsLayoutAreMalformed) {
  for (const auto& [session, clips] : {std::pair<std::uint16_t, std::uint16_t>{1, 2}, {2, 1}}) {
    SCOPED_TRACE(std::to_string(session) + " reading " + std::to_string(clips));
    const protocol::Error error = refusal(session, clips);
    EXPECT_EQ(error.code, ErrorCode::malformed_payload) << error.text;
    EXPECT_EQ(error.text.rfind("CLIPS", 0), 0u) << error.text;
  }
}

}  // namespace
}  // namespace mocap::test
