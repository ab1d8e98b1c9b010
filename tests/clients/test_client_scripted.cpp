// The client library against a scripted server: pipelining, id matching, errors, POSE queueing.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/client/client.hpp"
#include "scripted_server.hpp"

namespace mocap::client {
namespace {

using protocol::Message;
using test::ScriptedServer;

protocol::Poses poses_at(double t) {
  return {.layout = {.kind = protocol::PoseKind::world_tips,
                     .velocities = false,
                     .bones = {0},
                     .values_per_bone = {3}},
          .clip_times = {t},
          .values = {t, 2 * t, 3 * t}};
}

protocol::Pose pose(std::uint32_t subscription, std::uint64_t sequence) {
  return {.subscription_id = subscription,
          .sequence = sequence,
          .server_time_ns = 1000 * sequence,
          .clip_time = 0.01 * static_cast<double>(sequence),
          .dropped_frames = 0,
          .layout = {.kind = protocol::PoseKind::world_tips,
                     .velocities = false,
                     .bones = {0},
                     .values_per_bone = {3}},
          .values = {1.0, 2.0, 3.0}};
}

ClientOptions quick() {
  ClientOptions options;
  options.timeout = std::chrono::milliseconds(3000);
  return options;
}

TEST(ClientScripted, HandshakeRecordsVersionAndCapabilities) {
  std::vector<std::uint16_t> offered;
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (const auto* hello = std::get_if<protocol::Hello>(&m.body)) {
      offered = hello->versions;
      return {ScriptedServer::welcome(m.request_id)};
    }
    return {};
  });
  const Client client(parse_endpoint(server.address()), quick());
  EXPECT_EQ(offered, (std::vector<std::uint16_t>{protocol::kProtocolVersion,
                                                 protocol::kOldestProtocolVersion}));
  EXPECT_EQ(client.version(), protocol::kProtocolVersion);
  EXPECT_EQ(client.welcome().server_name, "scripted 0.0");
  EXPECT_TRUE(client.has_capability("subscribe"));
  EXPECT_FALSE(client.has_capability("rig-control"));
}

// A server answering CLIPS in the layout of the version its WELCOME picked (SPEC.md 5.5).
std::vector<protocol::ClipInfo> clips_from_server_of_version(std::uint16_t version) {
  protocol::ClipInfo run;
  run.name = "run";
  run.duration_s = 1.0;
  run.fps = 120.0;
  run.frame_count = 121;
  run.loop = {.has_loop = true,
              .period_s = 0.5,
              .stride = {0.0, 0.0, 10.0},
              .first_frame = 30,
              .last_frame = 90};
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {ScriptedServer::welcome(m.request_id, version)};
    if (std::holds_alternative<protocol::ListClips>(m.body))
      return {{m.request_id, protocol::Clips{{run}}}};
    return {};
  });
  Client client(parse_endpoint(server.address()), quick());
  EXPECT_EQ(client.version(), version);
  return client.list_clips();
}

TEST(ClientScripted, ClipsCarryTheLoopWindowFromVersion2) {
  const std::vector<protocol::ClipInfo> clips = clips_from_server_of_version(2);
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].loop.first_frame, 30u);
  EXPECT_EQ(clips[0].loop.last_frame, 90u);
  EXPECT_EQ(clips[0].loop.period_s, 0.5);
}

TEST(ClientScripted, AVersion1ServersClipsDecodeWithoutTheWindow) {
  // The client offers 2 and 1 and decodes in the layout of the one picked.
  const std::vector<protocol::ClipInfo> clips = clips_from_server_of_version(1);
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_TRUE(clips[0].loop.has_loop);
  EXPECT_EQ(clips[0].loop.period_s, 0.5);
  EXPECT_EQ(clips[0].loop.first_frame, 0u);
  EXPECT_EQ(clips[0].loop.last_frame, 0u);
}

TEST(ClientScripted, RefusedHandshakeThrowsServerError) {
  ScriptedServer server([](const Message& m) -> std::vector<Message> {
    return {{m.request_id, protocol::Error{.code = protocol::ErrorCode::unsupported_version,
                                           .failed_type = 1,
                                           .text = "server speaks versions 7"}}};
  });
  try {
    Client client(parse_endpoint(server.address()), quick());
    FAIL() << "handshake succeeded";
  } catch (const ServerError& error) {
    EXPECT_EQ(error.code(), protocol::ErrorCode::unsupported_version);
    EXPECT_EQ(error.request_id(), 1u);
    EXPECT_EQ(error.text(), "server speaks versions 7");
    EXPECT_NE(std::string(error.what()).find("unsupported_version"), std::string::npos);
  }
}

TEST(ClientScripted, PipelinedRepliesInReverseOrderAreMatchedById) {
  std::vector<Message> held;  // QUERYs are answered in reverse once the fourth arrives
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {ScriptedServer::welcome(m.request_id)};
    const auto& query = std::get<protocol::Query>(m.body);
    if (query.clip == "missing")
      held.push_back({m.request_id, protocol::Error{.code = protocol::ErrorCode::unknown_clip,
                                                    .failed_type = 0x20,
                                                    .text = "no clip named \"missing\""}});
    else
      held.push_back({m.request_id, poses_at(query.times[0])});
    if (held.size() < 4) return {};
    return {held.rbegin(), held.rend()};
  });
  Client client(parse_endpoint(server.address()), quick());
  const std::vector<double> times{0.1, 0.2, 0.3};
  std::vector<protocol::Body> requests;
  for (const double t : times)
    requests.emplace_back(protocol::Query{.clip = "run", .bones = {}, .times = {t}});
  requests.emplace_back(protocol::Query{.clip = "missing", .bones = {}, .times = {0.0}});
  const std::vector<std::uint32_t> ids = client.send_batch(std::move(requests));
  ASSERT_EQ(ids.size(), 4u);
  for (std::size_t i = 0; i < 3; ++i) {
    const Message reply = client.wait(ids[i]);
    EXPECT_EQ(reply.request_id, ids[i]);
    EXPECT_EQ(std::get<protocol::Poses>(reply.body).clip_times[0], times[i]);
  }
  try {
    client.wait(ids[3]);
    FAIL() << "no ServerError";
  } catch (const ServerError& error) {
    EXPECT_EQ(error.code(), protocol::ErrorCode::unknown_clip);
    EXPECT_EQ(error.request_id(), ids[3]);
    EXPECT_EQ(error.failed_type(), 0x20);
  }
  EXPECT_THROW(client.wait(ids[0]), std::invalid_argument);  // already collected
}

TEST(ClientScripted, PosesArrivingBeforeAReplyAreQueuedForPoll) {
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {ScriptedServer::welcome(m.request_id)};
    if (std::holds_alternative<protocol::Subscribe>(m.body))
      return {{m.request_id, protocol::Subscribed{.subscription_id = 9, .rate_hz = 100.0}},
              {m.request_id, pose(9, 0)},
              {m.request_id, pose(9, 1)}};
    if (std::holds_alternative<protocol::StatsRequest>(m.body))
      return {
          {7, pose(9, 2)},  // a frame ahead of the reply
          {m.request_id, protocol::StatsReply{.entries = {{"clients", std::uint64_t{1}}}}},
          {5, pose(9, 3)},
          {5, protocol::Unsubscribed{.subscription_id = 9, .frames_sent = 4, .frames_dropped = 0}}};
    return {};
  });
  Client client(parse_endpoint(server.address()), quick());
  std::vector<std::uint64_t> sequences;
  bool ended = false;
  const protocol::Subscribed subscribed = client.subscribe(
      protocol::Subscribe{.clip = "run", .bones = {}},
      [&](const protocol::Pose& p) { sequences.push_back(p.sequence); },
      [&](const protocol::Unsubscribed& u) { ended = u.frames_sent == 4; });
  EXPECT_EQ(subscribed.subscription_id, 9u);
  EXPECT_TRUE(sequences.empty());  // delivered only from poll()
  const auto stats = client.stats();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].key, "clients");
  while (!ended && client.poll(std::chrono::milliseconds(2000)) > 0) {
  }
  client.poll(std::chrono::milliseconds(200));
  EXPECT_EQ(sequences, (std::vector<std::uint64_t>{0, 1, 2, 3}));
  EXPECT_TRUE(ended);
  EXPECT_FALSE(client.subscription_active(9));
}

TEST(ClientScripted, SilentServerTimesOutWithConnectionError) {
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Hello>(m.body))
      return {ScriptedServer::welcome(m.request_id)};
    return {};
  });
  ClientOptions options = quick();
  options.timeout = std::chrono::milliseconds(200);
  Client client(parse_endpoint(server.address()), options);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(client.list_clips(), ConnectionError);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
}

TEST(ClientScripted, MissingCapabilityIsRefusedLocally) {
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    Message welcome = ScriptedServer::welcome(m.request_id);
    std::get<protocol::Welcome>(welcome.body).capabilities = {"query"};
    return {welcome};
  });
  Client client(parse_endpoint(server.address()), quick());
  EXPECT_THROW(client.sync_clock(2), CapabilityError);
  EXPECT_THROW(client.stats(), CapabilityError);
}

TEST(ClientScripted, CatchUpNeedsItsCapability) {
  std::atomic<bool> subscribe_sent = false;
  ScriptedServer server([&](const Message& m) -> std::vector<Message> {
    if (std::holds_alternative<protocol::Subscribe>(m.body)) subscribe_sent = true;
    Message welcome = ScriptedServer::welcome(m.request_id);
    std::get<protocol::Welcome>(welcome.body).capabilities = {"subscribe"};
    return {welcome};
  });
  Client client(parse_endpoint(server.address()), quick());
  EXPECT_THROW(client.subscribe(protocol::Subscribe{.clip = "run", .bones = {}, .catch_up = true},
                                [](const protocol::Pose&) {}),
               CapabilityError);
  EXPECT_FALSE(subscribe_sent);
}

TEST(ClientScripted, ConnectionRefusedIsAConnectionError) {
  std::uint16_t port = 0;
  {
    ScriptedServer closed([](const Message&) { return std::vector<Message>{}; });
    port = closed.port();
  }
  EXPECT_THROW(Client(parse_endpoint("127.0.0.1:" + std::to_string(port)), quick()),
               ConnectionError);
  EXPECT_THROW(Client(parse_endpoint("unix:/nonexistent/mocapd.sock"), quick()), ConnectionError);
}

}  // namespace
}  // namespace mocap::client
