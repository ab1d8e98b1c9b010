// The real mocapd process: the stream thread against the I/O thread. Unsubscribing, closing and
// reloading while frames are being sent, and many sessions subscribing at once.

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::test {
namespace {

protocol::Subscribe fast_subscription(const std::string& clip, double rate_hz) {
  protocol::Subscribe request;
  request.clip = clip;
  request.mode = protocol::QueryMode::raw;
  request.kind = protocol::PoseKind::world_transforms;
  request.repeat = true;
  request.rate_hz = rate_hz;
  request.start_time = 0.0;
  request.speed = 1.0;
  return request;
}

// Per subscription: POSE frames seen, and whether one came after its UNSUBSCRIBED.
struct Tally {
  std::uint64_t poses = 0;
  std::uint64_t last_sequence = 0;
  bool ended = false;
  bool pose_after_end = false;
  bool sequence_broken = false;
  protocol::Unsubscribed done;
};

// Reads until `until` (or until the reply to `wanted` arrives, which is returned), counting
// every POSE and UNSUBSCRIBED on the way; checks SPEC 5.12 sequence bookkeeping.
std::optional<protocol::Message> read_streams(
    Client& client, std::map<std::uint32_t, Tally>& tallies,
    std::map<std::uint32_t, std::uint32_t>& unsubscribe_ids,
    std::chrono::steady_clock::time_point until, std::optional<std::uint32_t> wanted = {}) {
  while (std::chrono::steady_clock::now() < until) {
    auto message = client.receive(std::chrono::milliseconds(200));
    if (!message) continue;
    if (auto* pose = std::get_if<protocol::Pose>(&message->body)) {
      Tally& tally = tallies[pose->subscription_id];
      if (tally.ended) tally.pose_after_end = true;
      if (tally.poses > 0 && pose->sequence != tally.last_sequence + 1 + pose->dropped_frames)
        tally.sequence_broken = true;
      tally.last_sequence = pose->sequence;
      ++tally.poses;
    } else if (auto* end = std::get_if<protocol::Unsubscribed>(&message->body)) {
      Tally& tally = tallies[end->subscription_id];
      EXPECT_EQ(unsubscribe_ids[end->subscription_id], message->request_id);
      tally.ended = true;
      tally.done = *end;
      if (wanted == message->request_id) return message;
    } else if (wanted == message->request_id) {
      return message;
    }
  }
  return std::nullopt;
}

// Sends a request while streams run and returns its reply; frames on the way are counted.
protocol::Message request(Client& client, std::uint32_t request_id, protocol::Body body,
                          std::map<std::uint32_t, Tally>& tallies,
                          std::map<std::uint32_t, std::uint32_t>& unsubscribe_ids) {
  client.send(request_id, std::move(body));
  auto reply = read_streams(client, tallies, unsubscribe_ids,
                            std::chrono::steady_clock::now() + std::chrono::seconds(5), request_id);
  if (!reply) throw std::runtime_error("no reply to request " + std::to_string(request_id));
  return *reply;
}

std::uint32_t subscribe(Client& client, std::uint32_t request_id,
                        const protocol::Subscribe& subscribe_request,
                        std::map<std::uint32_t, Tally>& tallies,
                        std::map<std::uint32_t, std::uint32_t>& unsubscribe_ids) {
  const auto reply = request(client, request_id, subscribe_request, tallies, unsubscribe_ids);
  if (!std::holds_alternative<protocol::Subscribed>(reply.body))
    throw std::runtime_error("SUBSCRIBE not answered with SUBSCRIBED");
  return std::get<protocol::Subscribed>(reply.body).subscription_id;
}

struct StreamThreading {
  int threads;
  int standby_us;  // server.stream_standby_us
  std::string name() const {
    return std::to_string(threads) + "_threads" + (standby_us > 0 ? "_standby" : "");
  }
};

// Each case runs with one stream thread, with three (server.stream_threads: a fast lane and two
// threads dealt the slower streams, so one session's streams land on different threads), and
// with three and a standby so short that it often takes the fast streams' frames, racing the
// lane for the same heap.
class DaemonStreamConcurrency : public ::testing::TestWithParam<StreamThreading> {
 protected:
  void SetUp() override {
    config_dir_ = std::filesystem::temp_directory_path() /
                  ("mocapd-threads-" + std::to_string(::getpid()) + "-" + GetParam().name());
    std::filesystem::create_directories(config_dir_);
    std::ofstream(config_dir_ / "mocapd.toml")
        << "[server]\nstream_threads = " << GetParam().threads
        << "\nstream_standby_us = " << GetParam().standby_us << "\n";
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{
        "--listen", "127.0.0.1:0", "--config", (config_dir_ / "mocapd.toml").string()});
  }
  void TearDown() override {
    daemon_.reset();
    std::error_code ignored;
    std::filesystem::remove_all(config_dir_, ignored);
  }
  const std::string& tcp() const { return daemon_->endpoints().at(0); }
  std::filesystem::path config_dir_;
  std::unique_ptr<DaemonProcess> daemon_;
};

INSTANTIATE_TEST_SUITE_P(StreamThreads, DaemonStreamConcurrency,
                         ::testing::Values(StreamThreading{1, 0}, StreamThreading{3, 0},
                                           StreamThreading{3, 20}),
                         [](const ::testing::TestParamInfo<StreamThreading>& param) {
                           return param.param.name();
                         });

TEST_P(DaemonStreamConcurrency, UnsubscribeWhileStreamingStopsExactlyThatStream) {
  Client client(tcp());
  client.handshake();
  std::vector<std::uint32_t> ids;
  std::map<std::uint32_t, Tally> tallies;
  std::map<std::uint32_t, std::uint32_t> unsubscribe_ids;
  for (std::uint32_t i = 0; i < 4; ++i)
    ids.push_back(
        subscribe(client, 10 + i, fast_subscription("demo", 2000.0), tallies, unsubscribe_ids));
  const auto now = [] { return std::chrono::steady_clock::now(); };
  read_streams(client, tallies, unsubscribe_ids, now() + std::chrono::milliseconds(200));
  // Two streams end mid-flight, pipelined with a TIME request; the other two go on.
  unsubscribe_ids[ids[0]] = 20;
  unsubscribe_ids[ids[2]] = 21;
  client.send(20, protocol::Unsubscribe{ids[0]});
  client.send(22, protocol::TimeRequest{1});
  client.send(21, protocol::Unsubscribe{ids[2]});
  read_streams(client, tallies, unsubscribe_ids, now() + std::chrono::milliseconds(400));
  for (const std::uint32_t id : {ids[0], ids[2]}) {
    const Tally& tally = tallies[id];
    ASSERT_TRUE(tally.ended) << "no UNSUBSCRIBED for " << id;
    EXPECT_FALSE(tally.pose_after_end) << id;
    EXPECT_FALSE(tally.sequence_broken) << id;
    EXPECT_EQ(tally.done.frames_sent, tally.poses) << id;
    EXPECT_EQ(tally.done.frames_sent + tally.done.frames_dropped, tally.last_sequence + 1) << id;
  }
  for (const std::uint32_t id : {ids[1], ids[3]}) {
    EXPECT_FALSE(tallies[id].ended);
    EXPECT_FALSE(tallies[id].sequence_broken);
    EXPECT_GT(tallies[id].poses, 100u) << "a 2 kHz stream over 0.6 s";
  }
  // Unsubscribing an ended stream is refused; the connection stays usable.
  const auto refused = request(client, 23, protocol::Unsubscribe{ids[0]}, tallies, unsubscribe_ids);
  ASSERT_TRUE(std::holds_alternative<protocol::Error>(refused.body));
  EXPECT_EQ(std::get<protocol::Error>(refused.body).code,
            protocol::ErrorCode::unknown_subscription);
}

// SUBSCRIBE arriving while a large answer is still being written: the rest of the answer
// and SUBSCRIBED leave through the I/O thread's write while the stream thread is sending
// another stream's frames on the same connection; no POSE of the new stream may come before
// its SUBSCRIBED (and nothing may interleave with the answer: the parser would fail).
TEST_P(DaemonStreamConcurrency, SubscribedPrecedesTheFirstPoseBehindAPendingWrite) {
  Client client(tcp(), 4096);
  client.handshake();
  std::map<std::uint32_t, Tally> tallies;
  std::map<std::uint32_t, std::uint32_t> unsubscribe_ids;
  const std::uint32_t running =
      subscribe(client, 10, fast_subscription("demo", 2000.0), tallies, unsubscribe_ids);
  auto big = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_transforms);
  for (int i = 0; i < 2000; ++i) big.times.push_back(0.0002 * i);  // ~3.7 MB of POSES
  for (std::uint32_t round = 0; round < 20; ++round) {
    const std::uint32_t query_id = 100 + 3 * round, subscribe_id = query_id + 1;
    client.send(query_id, big);
    // The answer (sampled on a worker) is then being written and the socket is full.
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    client.send(subscribe_id, fast_subscription("demo", 1000.0));
    std::optional<std::uint32_t> new_stream;
    bool answered = false;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!(answered && new_stream) && std::chrono::steady_clock::now() < until) {
      auto message = client.receive(std::chrono::milliseconds(200));
      if (!message) continue;
      if (auto* pose = std::get_if<protocol::Pose>(&message->body)) {
        ASSERT_TRUE(pose->subscription_id == running || pose->subscription_id == new_stream)
            << "round " << round << ": POSE of subscription " << pose->subscription_id
            << " before its SUBSCRIBED";
      } else if (message->request_id == query_id) {
        ASSERT_TRUE(std::holds_alternative<protocol::Poses>(message->body));
        answered = true;
      } else if (message->request_id == subscribe_id) {
        ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(message->body));
        new_stream = std::get<protocol::Subscribed>(message->body).subscription_id;
      }
    }
    ASSERT_TRUE(answered && new_stream) << "round " << round;
    unsubscribe_ids[*new_stream] = query_id + 2;
    const auto ended =
        request(client, query_id + 2, protocol::Unsubscribe{*new_stream}, tallies, unsubscribe_ids);
    ASSERT_TRUE(std::holds_alternative<protocol::Unsubscribed>(ended.body));
  }
}

TEST_P(DaemonStreamConcurrency, ClosingConnectionsMidStreamLeavesTheServerServing) {
  for (int round = 0; round < 3; ++round) {
    std::vector<std::unique_ptr<Client>> clients;
    for (int i = 0; i < 12; ++i) {
      // Small receive buffers: some of the closes land while a write is pending.
      auto client = std::make_unique<Client>(tcp(), i % 2 == 0 ? 4096 : 0);
      client->handshake();
      std::map<std::uint32_t, Tally> tallies;  // not checked: these connections are cut
      std::map<std::uint32_t, std::uint32_t> unsubscribe_ids;
      for (std::uint32_t s = 0; s < 3; ++s)
        subscribe(*client, 10 + s, fast_subscription("demo", 2000.0), tallies, unsubscribe_ids);
      clients.push_back(std::move(client));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    for (std::size_t i = 0; i < clients.size(); ++i) {
      if (i % 3 == 0) {
        // Reset instead of FIN: the server's next send fails with ECONNRESET/EPIPE.
        const linger hard{1, 0};
        ::setsockopt(clients[i]->fd(), SOL_SOCKET, SO_LINGER, &hard, sizeof hard);
      }
      clients[i].reset();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  Client probe(tcp());
  probe.handshake();
  std::uint64_t active = 1, connections = 0;
  for (std::uint32_t attempt = 0; attempt < 50; ++attempt) {
    active = stats_counter(probe, 100 + 2 * attempt, "subscriptions_active");
    connections = stats_counter(probe, 101 + 2 * attempt, "connections_active");
    if (active == 0 && connections == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(active, 0u);
  EXPECT_EQ(connections, 1u);
  // And it still streams.
  std::map<std::uint32_t, Tally> tallies;
  std::map<std::uint32_t, std::uint32_t> unsubscribe_ids;
  const std::uint32_t id =
      subscribe(probe, 300, fast_subscription("demo", 500.0), tallies, unsubscribe_ids);
  read_streams(probe, tallies, unsubscribe_ids,
               std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
  EXPECT_GT(tallies[id].poses, 20u);
}

TEST_P(DaemonStreamConcurrency, ManySessionsSubscribeAndUnsubscribeConcurrently) {
  constexpr int kThreads = 8;
  constexpr int kRounds = 15;
  std::atomic<int> failures{0};
  std::atomic<std::uint64_t> frames_seen{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      try {
        Client client(tcp());
        client.handshake();
        std::uint32_t request = 10;
        for (int round = 0; round < kRounds; ++round) {
          const double rate = (t + round) % 2 == 0 ? 1000.0 : 240.0;
          std::map<std::uint32_t, Tally> tallies;
          std::map<std::uint32_t, std::uint32_t> unsubscribe_ids;
          const std::uint32_t id = subscribe(client, request++, fast_subscription("demo", rate),
                                             tallies, unsubscribe_ids);
          const std::uint32_t unsubscribe_id = request++;
          unsubscribe_ids[id] = unsubscribe_id;
          read_streams(client, tallies, unsubscribe_ids,
                       std::chrono::steady_clock::now() + std::chrono::milliseconds(20 + 5 * t));
          client.send(unsubscribe_id, protocol::Unsubscribe{id});
          const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
          while (!tallies[id].ended && std::chrono::steady_clock::now() < until)
            read_streams(client, tallies, unsubscribe_ids,
                         std::chrono::steady_clock::now() + std::chrono::milliseconds(50));
          const Tally& tally = tallies[id];
          if (!tally.ended || tally.pose_after_end || tally.sequence_broken ||
              tally.done.frames_sent != tally.poses || tally.poses == 0)
            ++failures;
          frames_seen += tally.poses;
        }
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  Client probe(tcp());
  probe.handshake();
  EXPECT_EQ(stats_counter(probe, 2, "subscriptions_active"), 0u);
  EXPECT_GE(stats_counter(probe, 3, "frames_sent"), frames_seen.load());
}

TEST(DaemonStreamReload, ReloadWhileStreamingKeepsTheStreamOnItsClip) {
  const auto dir = make_temp_dir();
  const motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
  const motion::AmcMotion walk =
      motion::make_synthetic_motion(asf, motion::SynthKind::walk, 1.0, 120.0);
  std::ofstream(dir / "synth.asf") << motion::write_asf(asf);
  std::ofstream(dir / "walk.amc") << motion::write_amc(walk, asf);
  const auto write_config = [&](const std::string& name) {
    std::ofstream(dir / "mocapd.toml", std::ios::trunc)
        << "[[clip]]\nname = \"" << name << "\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n";
  };
  write_config("walk");
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  std::map<std::uint32_t, Tally> tallies;
  std::map<std::uint32_t, std::uint32_t> unsubscribe_ids;
  const std::uint32_t id =
      subscribe(client, 5, fast_subscription("walk", 1000.0), tallies, unsubscribe_ids);
  unsubscribe_ids[id] = 9;
  read_streams(client, tallies, unsubscribe_ids,
               std::chrono::steady_clock::now() + std::chrono::milliseconds(100));
  const std::uint64_t before = tallies[id].poses;
  // The new set has no "walk": the stream keeps its clip, new requests see the new set.
  write_config("other");
  for (std::uint32_t round = 0; round < 3; ++round) {
    const auto reply =
        request(client, 6 + round * 10, protocol::Reload{}, tallies, unsubscribe_ids);
    ASSERT_TRUE(std::holds_alternative<protocol::Reloaded>(reply.body));
  }
  const auto refused =
      request(client, 7, fast_subscription("walk", 10.0), tallies, unsubscribe_ids);
  ASSERT_TRUE(std::holds_alternative<protocol::Error>(refused.body));
  EXPECT_EQ(std::get<protocol::Error>(refused.body).code, protocol::ErrorCode::unknown_clip);
  read_streams(client, tallies, unsubscribe_ids,
               std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
  EXPECT_GT(tallies[id].poses, before + 50) << "the stream stopped at the reload";
  EXPECT_FALSE(tallies[id].sequence_broken);
  EXPECT_FALSE(tallies[id].ended);
  client.send(9, protocol::Unsubscribe{id});
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (!tallies[id].ended && std::chrono::steady_clock::now() < until)
    read_streams(client, tallies, unsubscribe_ids,
                 std::chrono::steady_clock::now() + std::chrono::milliseconds(50));
  ASSERT_TRUE(tallies[id].ended);
  EXPECT_EQ(tallies[id].done.frames_sent, tallies[id].poses);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait_exit(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocap::test
