// The real mocapd process: subscriptions, slow consumers, bad frames, reload and shutdown.

#include <gtest/gtest.h>

#include <sched.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include "allowed_cpus.hpp"
#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;

protocol::Subscribe demo_subscription(double rate_hz) {
  protocol::Subscribe request;
  request.clip = "demo";
  request.mode = protocol::QueryMode::raw;
  request.kind = protocol::PoseKind::world_tips;
  request.repeat = true;
  request.rate_hz = rate_hz;
  request.start_time = 0.25;
  request.speed = 1.0;
  return request;
}

protocol::Error error_of(const protocol::Message& message) {
  EXPECT_TRUE(std::holds_alternative<protocol::Error>(message.body));
  if (auto* error = std::get_if<protocol::Error>(&message.body)) return *error;
  return {};
}

class DaemonStreams : public ::testing::Test {
 protected:
  void SetUp() override {
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{"--listen", "127.0.0.1:0"});
  }
  const std::string& tcp() const { return daemon_->endpoints().at(0); }
  std::unique_ptr<DaemonProcess> daemon_;
};

TEST_F(DaemonStreams, SubscribeAt100HzStreamsSteadyMonotonicFrames) {
  Client client(tcp());
  client.handshake();
  client.send(5, demo_subscription(100.0));
  const auto reply = client.expect_reply(5);
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(reply.body));
  const auto subscribed = std::get<protocol::Subscribed>(reply.body);
  EXPECT_NE(subscribed.subscription_id, 0u);
  EXPECT_EQ(subscribed.rate_hz, 100.0);

  std::vector<protocol::Pose> frames;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (std::chrono::steady_clock::now() < until) {
    auto message = client.receive(std::chrono::milliseconds(200));
    ASSERT_TRUE(message);
    ASSERT_TRUE(std::holds_alternative<protocol::Pose>(message->body));
    EXPECT_EQ(message->request_id, 5u);
    frames.push_back(std::get<protocol::Pose>(message->body));
  }
  client.send(6, protocol::Unsubscribe{subscribed.subscription_id});
  std::optional<protocol::Unsubscribed> done;
  while (auto message = client.receive(std::chrono::seconds(2))) {
    if (auto* pose = std::get_if<protocol::Pose>(&message->body)) {
      ASSERT_FALSE(done) << "POSE after UNSUBSCRIBED";
      frames.push_back(*pose);
    } else if (auto* end = std::get_if<protocol::Unsubscribed>(&message->body)) {
      EXPECT_EQ(message->request_id, 6u);
      done = *end;
      break;
    }
  }
  ASSERT_TRUE(done);
  // ~50 frame slots in 0.5 s (sequence counts slots, including any the server had to skip
  // when the loaded 2-core machine stalled it); generous bounds.
  EXPECT_GE(frames.back().sequence + 1, 40u);
  EXPECT_LE(frames.back().sequence + 1, 62u);
  EXPECT_GE(frames.size(), 30u);
  EXPECT_EQ(done->frames_sent, frames.size());
  EXPECT_EQ(frames.front().sequence, 0u);
  EXPECT_DOUBLE_EQ(frames.front().clip_time, 0.25);
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].sequence, frames[i - 1].sequence + 1 + frames[i].dropped_frames);
    EXPECT_GT(frames[i].server_time_ns, frames[i - 1].server_time_ns);
    // clip time = start + speed * elapsed, elapsed on the server's own clock.
    const double elapsed =
        1e-9 * static_cast<double>(frames[i].server_time_ns - frames.front().server_time_ns);
    EXPECT_NEAR(frames[i].clip_time, 0.25 + elapsed, 1e-6);
    EXPECT_EQ(frames[i].values.size(), frames[i].layout.bones.size() * 3);
  }
  // Absolute deadlines: frame n is due at start + n * 10 ms, so the span does not drift.
  const double span_s =
      1e-9 * static_cast<double>(frames.back().server_time_ns - frames.front().server_time_ns);
  EXPECT_NEAR(span_s, 0.01 * static_cast<double>(frames.back().sequence), 0.02);
}

TEST_F(DaemonStreams, NonRepeatingStreamEndsWithUnsubscribed) {
  Client client(tcp());
  client.handshake();
  protocol::Subscribe request = demo_subscription(200.0);
  request.repeat = false;
  request.start_time = 2.8;  // the clip is 2.875 s long
  request.bones = {0};
  client.send(7, request);
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(client.expect_reply(7).body));
  std::size_t poses = 0;
  double last_time = 0.0;
  for (;;) {
    auto message = client.receive(std::chrono::seconds(3));
    ASSERT_TRUE(message) << "stream did not end";
    if (auto* pose = std::get_if<protocol::Pose>(&message->body)) {
      ++poses;
      last_time = pose->clip_time;
      continue;
    }
    ASSERT_TRUE(std::holds_alternative<protocol::Unsubscribed>(message->body));
    EXPECT_EQ(message->request_id, 7u);
    break;
  }
  EXPECT_GE(poses, 5u);
  EXPECT_DOUBLE_EQ(last_time, 2.875);
}

TEST_F(DaemonStreams, SlowConsumerLosesOldestFramesWithCountsInTheNextFrame) {
  Client client(tcp(), 4096);  // a tiny receive buffer so the server's writes back up
  client.handshake();
  protocol::Subscribe request = demo_subscription(2000.0);
  request.kind = protocol::PoseKind::world_transforms;
  client.send(8, request);
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(client.expect_reply(8).body));
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // not reading
  std::vector<protocol::Pose> frames;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(400);
  while (std::chrono::steady_clock::now() < until) {
    auto message = client.receive(std::chrono::milliseconds(200));
    ASSERT_TRUE(message);
    if (auto* pose = std::get_if<protocol::Pose>(&message->body)) frames.push_back(*pose);
  }
  ASSERT_GT(frames.size(), 10u);
  std::uint64_t dropped = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].sequence, frames[i - 1].sequence + 1 + frames[i].dropped_frames) << i;
    dropped += frames[i].dropped_frames;
  }
  EXPECT_GT(dropped, 100u) << "a 1.2 s stall at 2000 Hz must drop frames";
  // The server stays responsive to the same connection.
  client.send(9, protocol::TimeRequest{1});
  EXPECT_TRUE(std::holds_alternative<protocol::TimeReply>(client.expect_reply(9).body));
}

TEST_F(DaemonStreams, SubscribeRejectsBadArguments) {
  Client client(tcp());
  client.handshake();
  protocol::Subscribe request = demo_subscription(50.0);
  request.bones = {0, 999};
  client.send(10, request);
  auto error = error_of(client.expect_reply(10));
  EXPECT_EQ(error.code, ErrorCode::invalid_argument);
  EXPECT_NE(error.text.find("SUBSCRIBE.bones[1]"), std::string::npos) << error.text;
  request.bones = {};
  request.kind = protocol::PoseKind::world_tips;
  request.mode = protocol::QueryMode::raw;
  request.rate_hz = 1e6;
  client.send(12, request);
  const auto reply = client.expect_reply(12);
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(reply.body));
  EXPECT_EQ(std::get<protocol::Subscribed>(reply.body).rate_hz, 2000.0);
}

TEST_F(DaemonStreams, RecoverableBadFramesAreAnsweredAndTheSessionGoesOn) {
  Client client(tcp());
  client.handshake();
  client.send_bytes(raw_frame(0x0777, 0, 21, {std::byte{1}, std::byte{2}}));
  auto error = error_of(client.expect_reply(21));
  EXPECT_EQ(error.code, ErrorCode::unknown_type);
  EXPECT_EQ(error.failed_type, 0x0777);
  client.send_bytes(raw_frame(0x0040, 1, 22, std::vector<std::byte>(8)));
  EXPECT_EQ(error_of(client.expect_reply(22)).code, ErrorCode::bad_flags);
  // QUERY with an empty payload: the decoder names the field that ran out.
  client.send_bytes(raw_frame(0x0020, 0, 23, {}));
  error = error_of(client.expect_reply(23));
  EXPECT_EQ(error.code, ErrorCode::malformed_payload);
  EXPECT_NE(error.text.find("QUERY"), std::string::npos) << error.text;
  // A server-to-client message sent by the client.
  client.send(24, protocol::Subscribed{1, 10.0});
  EXPECT_EQ(error_of(client.expect_reply(24)).code, ErrorCode::unexpected_message);
  client.send(25, protocol::TimeRequest{5});
  EXPECT_TRUE(std::holds_alternative<protocol::TimeReply>(client.expect_reply(25).body));
}

TEST_F(DaemonStreams, BadMagicIsFatal) {
  Client client(tcp());
  client.handshake();
  const std::string http = "GET / HTTP/1.1\r\n\r\n";
  std::vector<std::byte> bytes(http.size());
  std::memcpy(bytes.data(), http.data(), http.size());
  client.send_bytes(bytes);
  const auto error = error_of(client.expect_reply(0));
  EXPECT_EQ(error.code, ErrorCode::bad_magic);
  EXPECT_TRUE(client.closed_by_server());
}

TEST_F(DaemonStreams, OversizedFrameIsFatal) {
  Client client(tcp());
  client.handshake();
  client.send_bytes(raw_frame(0x0020, 0, 31, {}, 17u * 1024u * 1024u));
  const auto error = error_of(client.expect_reply(31));
  EXPECT_EQ(error.code, ErrorCode::frame_too_large);
  EXPECT_TRUE(client.closed_by_server());
  // Other connections are unaffected.
  Client other(tcp());
  EXPECT_EQ(other.handshake().version, protocol::kProtocolVersion);
}

TEST_F(DaemonStreams, SigtermExitsCleanlyWithOpenSessions) {
  Client client(tcp());
  client.handshake();
  client.send(5, demo_subscription(100.0));
  client.expect_reply(5);
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->wait_exit(), 0);
  EXPECT_TRUE(client.closed_by_server());
}

TEST(DaemonLimits, HandshakeTimeoutAndMaxConnections) {
  const auto dir = make_temp_dir();
  std::ofstream(dir / "limits.toml")
      << "[server]\nlisten = [\"127.0.0.1:0\"]\nhandshake_timeout_ms = 300\nmax_connections = 1\n";
  DaemonProcess daemon({"--config", (dir / "limits.toml").string()});
  {
    Client silent(daemon.endpoints().at(0));
    const auto started = std::chrono::steady_clock::now();
    const auto error = error_of(silent.expect_reply(0, std::chrono::seconds(3)));
    EXPECT_EQ(error.code, ErrorCode::handshake_required);
    EXPECT_GE(std::chrono::steady_clock::now() - started, std::chrono::milliseconds(250));
    EXPECT_TRUE(silent.closed_by_server());
  }
  // The server lingers 200 ms after a fatal ERROR before the slot is free again.
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  Client first(daemon.endpoints().at(0));
  first.handshake();
  Client second(daemon.endpoints().at(0));
  const auto refused = error_of(second.expect_reply(0));
  EXPECT_EQ(refused.code, ErrorCode::resource_exhausted);
  EXPECT_NE(refused.text.find("max_connections"), std::string::npos) << refused.text;
  EXPECT_TRUE(second.closed_by_server());
  std::filesystem::remove_all(dir);
}

// Reload: clip files and a config written to a temp dir (synthetic data, no shared files).
class DaemonReload : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir();
    const motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
    const motion::AmcMotion walk =
        motion::make_synthetic_motion(asf, motion::SynthKind::walk, 1.0, 120.0);
    std::ofstream(dir_ / "synth.asf") << motion::write_asf(asf);
    std::ofstream(dir_ / "walk.amc") << motion::write_amc(walk, asf);
    write_config("[[clip]]\nname = \"walk\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void write_config(const std::string& text) {
    std::ofstream(dir_ / "mocapd.toml", std::ios::trunc) << text;
  }
  std::vector<std::string> clip_names(Client& client, std::uint32_t id) {
    client.send(id, protocol::ListClips{});
    const auto reply = client.expect_reply(id);
    std::vector<std::string> names;
    for (const auto& clip : std::get<protocol::Clips>(reply.body).clips) names.push_back(clip.name);
    return names;
  }
  // Whether a QUERY for `clip` on this connection is answered with POSES (else unknown_clip).
  bool query_answered(Client& client, std::uint32_t id, const std::string& clip) {
    client.send(id, protocol::Query{.clip = clip,
                                    .mode = protocol::QueryMode::raw,
                                    .kind = protocol::PoseKind::world_tips,
                                    .bones = {},
                                    .times = {0.25}});
    const auto reply = client.expect_reply(id);
    if (std::holds_alternative<protocol::Poses>(reply.body)) return true;
    EXPECT_EQ(error_of(reply).code, ErrorCode::unknown_clip);
    return false;
  }
  std::filesystem::path dir_;
};

TEST_F(DaemonReload, ReloadMessageAndSighupSwapClipsAndSurviveBrokenConfigs) {
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", (dir_ / "mocapd.toml").string(),
                        "--auth-token", "s3cret"});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  EXPECT_EQ(clip_names(client, 2), std::vector<std::string>{"walk"});
  EXPECT_TRUE(query_answered(client, 20, "walk"));
  EXPECT_FALSE(query_answered(client, 21, "walk2"));

  client.send(3, protocol::Reload{"wrong"});
  EXPECT_EQ(error_of(client.expect_reply(3)).code, ErrorCode::unauthorized);

  write_config(
      "[[clip]]\nname = \"walk\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n"
      "[[clip]]\nname = \"walk2\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\nfps = 60\n");
  client.send(4, protocol::Reload{"s3cret"});
  auto reply = client.expect_reply(4);
  ASSERT_TRUE(std::holds_alternative<protocol::Reloaded>(reply.body));
  EXPECT_EQ(std::get<protocol::Reloaded>(reply.body).clip_count, 2u);
  EXPECT_EQ(clip_names(client, 5), (std::vector<std::string>{"walk", "walk2"}));
  // The same connection's QUERYs see the new set (the session's cached set is replaced).
  EXPECT_TRUE(query_answered(client, 22, "walk2"));

  // A broken config: the reload fails, says where, and the old clips stay.
  write_config("[[clip]]\nname = \"walk\"\nskeleton = 42\n");
  client.send(6, protocol::Reload{"s3cret"});
  const auto error = error_of(client.expect_reply(6));
  EXPECT_EQ(error.code, ErrorCode::invalid_argument);
  EXPECT_NE(error.text.find("mocapd.toml:3:12"), std::string::npos) << error.text;
  EXPECT_NE(error.text.find("clip[0].skeleton"), std::string::npos) << error.text;
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(clip_names(client, 7), (std::vector<std::string>{"walk", "walk2"}));

  // A bad clip file named with its line.
  std::ofstream(dir_ / "bad.amc") << ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 x\n";
  write_config("[[clip]]\nname = \"bad\"\nskeleton = \"synth.asf\"\nmotion = \"bad.amc\"\n");
  client.send(8, protocol::Reload{"s3cret"});
  const auto clip_error = error_of(client.expect_reply(8));
  EXPECT_NE(clip_error.text.find("bad.amc:4"), std::string::npos) << clip_error.text;

  // SIGHUP with a good config swaps.
  write_config("[[clip]]\nname = \"again\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n");
  daemon.signal(SIGHUP);
  std::vector<std::string> names;
  for (int attempt = 0; attempt < 50 && names != std::vector<std::string>{"again"}; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    names = clip_names(client, 100 + static_cast<std::uint32_t>(attempt));
  }
  EXPECT_EQ(names, std::vector<std::string>{"again"});
  EXPECT_TRUE(query_answered(client, 23, "again"));
  EXPECT_FALSE(query_answered(client, 24, "walk"));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait_exit(), 0);
}

TEST_F(DaemonReload, BrokenStartupConfigExitsWithUsageError) {
  write_config("[server]\nlisten = [\"127.0.0.1:0\"]\nworker_thread = 4\n");
  DaemonProcess daemon({"--config", (dir_ / "mocapd.toml").string()}, false);
  EXPECT_EQ(daemon.wait_exit(), 2);
}

// The thread of a running mocapd with this name; -1 when absent.
pid_t stream_thread_of(pid_t daemon, const std::string& wanted = "mocapd-stream") {
  const auto tasks = std::filesystem::path("/proc") / std::to_string(daemon) / "task";
  for (const auto& task : std::filesystem::directory_iterator(tasks)) {
    std::string name;
    std::getline(std::ifstream(task.path() / "comm"), name);
    if (name == wanted) return static_cast<pid_t>(std::stol(task.path().filename()));
  }
  return -1;
}

// Whether this process may switch a thread to SCHED_FIFO (it switches itself back).
bool may_use_sched_fifo() {
  sched_param probe{};
  probe.sched_priority = 1;
  if (::sched_setscheduler(0, SCHED_FIFO, &probe) != 0) return false;
  probe.sched_priority = 0;
  ::sched_setscheduler(0, SCHED_OTHER, &probe);
  return true;
}

// A mocapd on a free loopback port with these [server] keys.
std::unique_ptr<DaemonProcess> daemon_with_server_keys(const std::string& keys) {
  static int made = 0;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("mocapd-keys-" + std::to_string(::getpid()) + "-" + std::to_string(made++));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "mocapd.toml") << "[server]\n" << keys;
  auto daemon = std::make_unique<DaemonProcess>(std::vector<std::string>{
      "--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()});
  std::filesystem::remove_all(dir);  // read at start-up
  return daemon;
}

// Subscribes to the demo clip at `rate_hz` and expects ten POSE frames, two seconds each at most.
void expect_ten_poses(const std::string& endpoint, double rate_hz) {
  Client client(endpoint);
  client.handshake();
  client.send(3, demo_subscription(rate_hz));
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(client.expect_reply(3).body));
  for (int i = 0; i < 10; ++i) {
    auto message = client.receive(std::chrono::seconds(2));
    ASSERT_TRUE(message);
    EXPECT_TRUE(std::holds_alternative<protocol::Pose>(message->body));
  }
}

TEST(DaemonStreamThread, RunsAtTheConfiguredRealtimePriority) {
  if (!may_use_sched_fifo())
    GTEST_SKIP() << "this process may not use SCHED_FIFO (no CAP_SYS_NICE / RLIMIT_RTPRIO)";

  const auto realtime_daemon = daemon_with_server_keys("stream_realtime_priority = 7\n");
  const DaemonProcess& realtime = *realtime_daemon;
  DaemonProcess normal({"--listen", "127.0.0.1:0"});

  const pid_t realtime_thread = stream_thread_of(realtime.pid());
  ASSERT_GT(realtime_thread, 0);
  EXPECT_EQ(::sched_getscheduler(realtime_thread), SCHED_FIFO);
  sched_param param{};
  ASSERT_EQ(::sched_getparam(realtime_thread, &param), 0);
  EXPECT_EQ(param.sched_priority, 7);

  const pid_t normal_thread = stream_thread_of(normal.pid());
  ASSERT_GT(normal_thread, 0);
  EXPECT_EQ(::sched_getscheduler(normal_thread), SCHED_OTHER);

  // A real-time stream thread still streams.
  expect_ten_poses(realtime.endpoints().at(0), 200.0);
}

TEST(DaemonStreamThread, FastLaneIsRealtimeAndTheBulkThreadsAreNot) {
  if (!may_use_sched_fifo())
    GTEST_SKIP() << "this process may not use SCHED_FIFO (no CAP_SYS_NICE / RLIMIT_RTPRIO)";

  const auto lane_daemon =
      daemon_with_server_keys("stream_threads = 3\nstream_realtime_priority = 9\n");
  const DaemonProcess& daemon = *lane_daemon;

  EXPECT_EQ(stream_thread_of(daemon.pid()), -1);  // no single "mocapd-stream" any more
  const pid_t lane = stream_thread_of(daemon.pid(), "mocapd-stream-0");
  ASSERT_GT(lane, 0);
  EXPECT_EQ(::sched_getscheduler(lane), SCHED_FIFO);
  for (const char* bulk : {"mocapd-stream-1", "mocapd-stream-2"}) {
    const pid_t thread = stream_thread_of(daemon.pid(), bulk);
    ASSERT_GT(thread, 0) << bulk;
    EXPECT_EQ(::sched_getscheduler(thread), SCHED_OTHER) << bulk;
  }

  // A fast and two slow streams on one connection (three threads write one socket) all flow.
  Client client(daemon.endpoints().at(0));
  client.handshake();
  std::map<std::uint32_t, int> poses;
  for (const auto& [id, rate] : {std::pair{3u, 1000.0}, {4u, 100.0}, {5u, 120.0}}) {
    client.send(id, demo_subscription(rate));
    const auto reply = client.expect_reply(id);
    ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(reply.body));
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(400);
  while (std::chrono::steady_clock::now() < until) {
    auto message = client.receive(std::chrono::seconds(2));
    ASSERT_TRUE(message);
    ASSERT_TRUE(std::holds_alternative<protocol::Pose>(message->body));
    ++poses[message->request_id];
  }
  EXPECT_GT(poses[3], 200);  // ~400 at 1 kHz
  EXPECT_GT(poses[4], 20);   // ~40 at 100 Hz
  EXPECT_GT(poses[5], 24);   // ~48 at 120 Hz
}

TEST(DaemonStreamThread, BulkThreadsRunAtTheirOwnRealtimePriority) {
  if (!may_use_sched_fifo())
    GTEST_SKIP() << "this process may not use SCHED_FIFO (no CAP_SYS_NICE / RLIMIT_RTPRIO)";

  const auto daemon_process = daemon_with_server_keys(
      "stream_threads = 3\nstream_realtime_priority = 9\nstream_bulk_realtime_priority = 4\n");
  const DaemonProcess& daemon = *daemon_process;
  for (const auto& [name, priority] :
       {std::pair{"mocapd-stream-0", 9}, {"mocapd-stream-1", 4}, {"mocapd-stream-2", 4}}) {
    const pid_t thread = stream_thread_of(daemon.pid(), name);
    ASSERT_GT(thread, 0) << name;
    EXPECT_EQ(::sched_getscheduler(thread), SCHED_FIFO) << name;
    sched_param param{};
    ASSERT_EQ(::sched_getparam(thread, &param), 0) << name;
    EXPECT_EQ(param.sched_priority, priority) << name;
  }

  expect_ten_poses(daemon.endpoints().at(0), 120.0);
}

// The one CPU `thread` may run on; -1 when after two seconds it may still run on several (a
// thread pins itself when it starts, which may be just after the port file appeared).
int pinned_cpu(pid_t thread) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  do {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (::sched_getaffinity(thread, sizeof set, &set) == 0 && CPU_COUNT(&set) == 1)
      for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
        if (CPU_ISSET(cpu, &set)) return cpu;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (std::chrono::steady_clock::now() < give_up);
  return -1;
}

TEST(DaemonStreamThread, StandbyRunsOnAnotherCpuThanTheFastLane) {
  if (allowed_cpu_count() < 2) GTEST_SKIP() << "the standby needs two CPUs; this process has one";
  const bool realtime = may_use_sched_fifo();
  const auto daemon_process =
      daemon_with_server_keys(std::string("stream_threads = 2\nstream_standby_us = 250\n") +
                              (realtime ? "stream_realtime_priority = 9\n" : ""));
  const DaemonProcess& daemon = *daemon_process;
  const pid_t lane = stream_thread_of(daemon.pid(), "mocapd-stream-0");
  const pid_t standby = stream_thread_of(daemon.pid(), "mocapd-standby");
  ASSERT_GT(lane, 0);
  ASSERT_GT(standby, 0);
  const int lane_cpu = pinned_cpu(lane);
  const int standby_cpu = pinned_cpu(standby);
  EXPECT_GE(lane_cpu, 0);
  EXPECT_GE(standby_cpu, 0);
  EXPECT_NE(lane_cpu, standby_cpu);
  if (realtime) {  // the standby stands in for the lane, so it runs at the lane's priority
    EXPECT_EQ(::sched_getscheduler(standby), SCHED_FIFO);
    sched_param param{};
    ASSERT_EQ(::sched_getparam(standby, &param), 0);
    EXPECT_EQ(param.sched_priority, 9);
  }
  expect_ten_poses(daemon.endpoints().at(0), 500.0);
}

TEST(DaemonStreamThread, NoStandbyUnlessConfigured) {
  const auto daemon_process = daemon_with_server_keys("stream_threads = 2\n");
  EXPECT_GT(stream_thread_of(daemon_process->pid(), "mocapd-stream-0"), 0);
  EXPECT_EQ(stream_thread_of(daemon_process->pid(), "mocapd-standby"), -1);
}

}  // namespace
}  // namespace mocap::test
