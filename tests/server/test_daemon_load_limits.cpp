// Load-time validation in mocapd. Rule: anything the server accepts at load time it can serve,
// so the wire's limits (protocol/SPEC.md) are checked when clips load, bad input is refused
// with a located error, and no load step blocks a reload or shutdown.

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "acclaim_fixtures.hpp"
#include "clip_messages.hpp"
#include "clip_store.hpp"
#include "config.hpp"
#include "daemon_harness.hpp"
#include "mocap/protocol/encode.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;

// "line:column" (1-based) of the first `needle` in `text`.
std::string line_column_of(std::string_view text, std::string_view needle) {
  const std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string_view::npos) << needle;
  const std::string_view before = text.substr(0, at);
  const std::size_t line_start = before.rfind('\n');
  const std::size_t line = static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
  const std::size_t column = line_start == std::string_view::npos ? at + 1 : at - line_start;
  return std::to_string(line + 1) + ":" + std::to_string(column);
}

class LoadLimits : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir();
    spdlog::set_level(spdlog::level::warn);  // in-process loads log every clip (and its name)
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path write(const std::string& name, std::string_view text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }
  static daemon::ClipSpec spec(std::string name, const std::filesystem::path& skeleton,
                               const std::filesystem::path& motion) {
    daemon::ClipSpec clip;
    clip.name = std::move(name);
    clip.skeleton = skeleton;
    clip.motion = motion;
    clip.origin = "test";
    return clip;
  }
  // build_clip_set's error, or "(loaded)".
  static std::string load_error(const std::vector<daemon::ClipSpec>& specs) {
    try {
      daemon::build_clip_set(specs);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(loaded)";
  }

  std::filesystem::path dir_;
};

TEST_F(LoadLimits, ExtremeBoneDirectionIsRefusedWithItsLocation) {
  // Before: accepted, the offset overflowed and POSES carried NaN.
  const std::string text = replace_once(kMiniAsf, "direction 0 0 1", "direction 1e308 1e308 1e308");
  const auto asf = write("bad.asf", text);
  const std::string error = load_error({spec("bad", asf, write("m.amc", kMiniAmc))});
  EXPECT_NE(error.find(asf.string() + ":" + line_column_of(text, "1e308")), std::string::npos)
      << error;
  EXPECT_NE(error.find("beyond"), std::string::npos) << error;

  const std::string length = replace_once(kMiniAsf, "length 7.5", "length 1e300");
  const auto long_asf = write("long.asf", length);
  const std::string long_error = load_error({spec("long", long_asf, dir_ / "m.amc")});
  EXPECT_NE(long_error.find(long_asf.string() + ":" + line_column_of(length, "1e300")),
            std::string::npos)
      << long_error;
}

TEST_F(LoadLimits, FrameValuesBeyondTheBoundAreRefusedWithTheirLocation) {
  const std::string motion = replace_once(kMiniAmc, "root 1.5", "root 1e306");
  const auto amc = write("far.amc", motion);
  const std::string error = load_error({spec("far", write("mini.asf", kMiniAsf), amc)});
  EXPECT_NE(error.find(amc.string() + ":" + line_column_of(motion, "1e306")), std::string::npos)
      << error;
}

TEST_F(LoadLimits, LimitsWithMinAboveMaxAreRefusedWithTheirLocation) {
  // Before: accepted, then every GET_SKELETON of the clip was answered `internal`.
  const std::string text = replace_once(kMiniAsf, "(-45.0 90.0)", "(90.0 -45.0)");
  const auto asf = write("limits.asf", text);
  const std::string error = load_error({spec("limits", asf, write("m.amc", kMiniAmc))});
  EXPECT_NE(error.find(asf.string() + ":" + line_column_of(text, "(90.0 -45.0)")),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("lower limit 90 is above the upper limit -45"), std::string::npos) << error;
}

TEST_F(LoadLimits, SkeletonsOverTheWireBoneLimitAreRefusedWhileParsing) {
  // 70001 bones with the root. Before: loaded (slowly), then every SKELETON and QUERY failed.
  const std::string text = chain_asf(70000);
  const auto asf = write("big.asf", text);
  const auto amc = write("root.amc", ":DEGREES\n1\nroot 0 0 0\n2\nroot 1 0 0\n");
  const auto started = std::chrono::steady_clock::now();
  const std::string error = load_error({spec("big", asf, amc)});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const std::string at = line_column_of(text, "begin\n    name b65535\n");
  EXPECT_NE(error.find(asf.string() + ":" + at), std::string::npos) << error.substr(0, 400);
  EXPECT_NE(error.find("at most 65535"), std::string::npos) << error.substr(0, 400);
  EXPECT_NE(error.find("bone_count is a u16"), std::string::npos) << error.substr(0, 400);
  EXPECT_LT(seconds, 5.0) << "refused only after reading the whole file";
}

TEST_F(LoadLimits, ChainsDeeperThanTheServedDepthAreRefusedWhileParsing) {
  // A chain of 65534 bones used to take minutes and gigabytes to fit, holding up reload and
  // shutdown; the served depth is bounded so every accepted skeleton loads quickly.
  const auto amc = write("root.amc", ":DEGREES\n1\nroot 0 0 0\n2\nroot 1 0 0\n");
  const int deepest = static_cast<int>(daemon::kMaxServedDepth);
  EXPECT_EQ(load_error({spec("deepest", write("deepest.asf", chain_asf(deepest)), amc)}),
            "(loaded)");
  const std::string text = chain_asf(deepest + 1);
  const auto asf = write("deeper.asf", text);
  const std::string error = load_error({spec("deeper", asf, amc)});
  const std::string last = "b" + std::to_string(deepest + 1);
  const std::string at = line_column_of(text, last + "\n  end");
  EXPECT_NE(error.find("bone '" + last + "' would be " + std::to_string(deepest + 1) +
                       " bones below the root; at most " + std::to_string(deepest)),
            std::string::npos)
      << error;
  EXPECT_NE(error.find(asf.string() + ":" + at), std::string::npos) << error;
}

TEST(LoadLimitsWire, TheBoneLimitIsWhatSkeletonCanCarry) {
  // kMaxServedBones bones encode as a SKELETON; one more does not.
  motion::AsfSkeleton asf;
  asf.name = "wide";
  asf.bones.resize(daemon::kMaxServedBones);
  for (std::size_t b = 0; b < asf.bones.size(); ++b) {
    asf.bones[b].name = "b" + std::to_string(b);
    asf.bones[b].parent = b == 0 ? -1 : 0;
  }
  std::vector<std::byte> frame;
  EXPECT_NO_THROW(protocol::encode({1, daemon::skeleton_message("wide", asf)}, frame));
  asf.bones.push_back(asf.bones.back());
  asf.bones.back().name = "one_too_many";
  EXPECT_THROW(protocol::encode({1, daemon::skeleton_message("wide", asf)}, frame),
               protocol::EncodeError);
}

TEST_F(LoadLimits, ClipNamesThatCannotBeServedAreRefused) {
  const auto asf = write("mini.asf", kMiniAsf);
  const auto amc = write("m.amc", kMiniAmc);
  // Before: accepted, then LIST_CLIPS and STATS failed for every client.
  EXPECT_NE(load_error({spec("bad\xff", asf, amc)}).find("not valid UTF-8"), std::string::npos);
  // 65530 bytes fits a str but not the STATS key clip.NAME.duration_ms.
  const std::string error = load_error({spec(std::string(65530, 'n'), asf, amc)});
  EXPECT_NE(error.find("at most 65518"), std::string::npos) << error.substr(0, 300);
  EXPECT_EQ(load_error({spec(std::string(daemon::kMaxClipNameBytes, 'n'), asf, amc)}), "(loaded)");
}

TEST_F(LoadLimits, ClipSetWhoseStatsWouldNotFitIsRefused) {
  // 64 names at the length limit: each is fine, but their STATS entries (4 keys per clip)
  // exceed one STATS_REPLY payload. Before: accepted, then STATS failed for every client.
  const auto asf = write("mini.asf", kMiniAsf);
  const auto amc = write("m.amc", kMiniAmc);
  std::vector<daemon::ClipSpec> specs;
  for (int i = 0; i < 64; ++i) {
    std::string name(daemon::kMaxClipNameBytes, 'n');
    name.replace(0, 2, std::to_string(10 + i));
    specs.push_back(spec(name, asf, amc));
    specs.back().loop = daemon::parse_loop_choice("off");
  }
  const std::string error = load_error(specs);
  EXPECT_NE(error.find("STATS entries"), std::string::npos) << error.substr(0, 300);
  // Fewer clips fit, and their STATS entries encode.
  specs.resize(8);
  const auto set = daemon::build_clip_set(specs);
  protocol::StatsReply stats;
  for (const auto& clip : set->clips()) daemon::append_clip_stats(*clip, stats.entries);
  std::vector<std::byte> frame;
  EXPECT_NO_THROW(protocol::encode({1, stats}, frame));
  EXPECT_NO_THROW(protocol::encode({1, daemon::clip_list(*set)}, frame));
}

// ---- the real daemon: one-frame clips, special files, empty reloads, bad --clip names ------

protocol::Error error_of(const protocol::Message& message) {
  EXPECT_TRUE(std::holds_alternative<protocol::Error>(message.body))
      << "type " << static_cast<int>(protocol::message_type(message.body));
  if (auto* error = std::get_if<protocol::Error>(&message.body)) return *error;
  return {};
}

class DaemonLoad : public LoadLimits {
 protected:
  void write_config(const std::string& text) const {
    std::filesystem::remove(dir_ / "mocapd.toml");
    write("mocapd.toml", text);
  }
  std::string config_path() const { return (dir_ / "mocapd.toml").string(); }
  static std::vector<std::string> clip_names(Client& client, std::uint32_t id) {
    client.send(id, protocol::ListClips{});
    const auto reply = client.expect_reply(id);
    std::vector<std::string> names;
    for (const auto& clip : std::get<protocol::Clips>(reply.body).clips) names.push_back(clip.name);
    return names;
  }
};

TEST_F(DaemonLoad, OneFrameClipIsServedInEveryModeAndKind) {
  write("mini.asf", kMiniAsf);
  write("one.amc", mini_amc_first_frame());
  // Before: the fit refused one frame, so mocapd did not start.
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--clip",
                        "one=" + (dir_ / "mini.asf").string() + ":" + (dir_ / "one.amc").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  client.send(2, protocol::ListClips{});
  const auto clips = std::get<protocol::Clips>(client.expect_reply(2).body).clips;
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].frame_count, 1u);
  EXPECT_EQ(clips[0].duration_s, 0.0);
  EXPECT_FALSE(clips[0].loop.has_loop);
  client.send(3, protocol::GetSkeleton{"one"});
  EXPECT_TRUE(std::holds_alternative<protocol::Skeleton>(client.expect_reply(3).body));

  std::uint32_t id = 10;
  const std::vector<double> kAmcValues{1, 2, 3, 4, 5, 6, 10, 20, 30, 40, 50};
  for (const auto kind : {protocol::PoseKind::dof_values, protocol::PoseKind::local_quaternions,
                          protocol::PoseKind::world_transforms, protocol::PoseKind::world_tips}) {
    std::vector<double> raw_pose;
    for (const auto mode : {protocol::QueryMode::raw, protocol::QueryMode::fit}) {
      for (const bool velocities : {false, true}) {
        SCOPED_TRACE("kind " + std::to_string(static_cast<int>(kind)) + " mode " +
                     std::to_string(static_cast<int>(mode)) + " velocities " +
                     std::to_string(velocities));
        client.send(id, protocol::Query{.clip = "one",
                                        .mode = mode,
                                        .kind = kind,
                                        .velocities = velocities,
                                        .bones = {},
                                        .times = {-1.0, 0.0, 0.5, 7.0}});
        const auto reply = client.expect_reply(id++);
        ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body)) << error_of(reply).text;
        const auto& poses = std::get<protocol::Poses>(reply.body);
        const std::size_t per_pose = poses.layout.values_per_pose();
        ASSERT_EQ(poses.values.size(), 4 * per_pose);
        for (std::size_t t = 0; t < 4; ++t) {
          EXPECT_EQ(poses.clip_times[t], 0.0);
          for (std::size_t k = 0; k < per_pose; ++k)  // every time gives the one pose
            EXPECT_EQ(poses.values[t * per_pose + k], poses.values[k]) << k;
        }
        if (velocities) continue;
        const std::vector<double> pose(poses.values.begin(),
                                       poses.values.begin() + static_cast<long>(per_pose));
        if (kind == protocol::PoseKind::dof_values && mode == protocol::QueryMode::raw) {
          EXPECT_EQ(pose, kAmcValues);
        }
        if (mode == protocol::QueryMode::raw) {
          raw_pose = pose;
        } else {
          ASSERT_EQ(pose.size(), raw_pose.size());
          for (std::size_t k = 0; k < pose.size(); ++k) EXPECT_NEAR(pose[k], raw_pose[k], 0.01);
        }
      }
    }
    // A loop needs a cycle: refused with the reason, for QUERY and SUBSCRIBE alike.
    client.send(id, protocol::Query{.clip = "one",
                                    .mode = protocol::QueryMode::loop,
                                    .kind = kind,
                                    .velocities = false,
                                    .bones = {},
                                    .times = {0.0}});
    const protocol::Error loop_error = error_of(client.expect_reply(id++));
    EXPECT_EQ(loop_error.code, ErrorCode::unsupported);
    EXPECT_NE(loop_error.text.find("one-frame"), std::string::npos) << loop_error.text;
  }

  for (const auto mode : {protocol::QueryMode::raw, protocol::QueryMode::fit}) {
    for (const bool repeat : {false, true}) {
      protocol::Subscribe request;
      request.clip = "one";
      request.mode = mode;
      request.kind = protocol::PoseKind::world_transforms;
      request.repeat = repeat;
      request.rate_hz = 200.0;
      client.send(id, request);
      const auto subscribed = client.expect_reply(id);
      ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(subscribed.body))
          << error_of(subscribed).text;
      const std::uint32_t subscription =
          std::get<protocol::Subscribed>(subscribed.body).subscription_id;
      int poses = 0;
      bool ended = false;
      while (!ended && poses < 5) {
        const auto message = client.receive(std::chrono::seconds(3));
        ASSERT_TRUE(message) << "the stream stopped without UNSUBSCRIBED";
        if (const auto* pose = std::get_if<protocol::Pose>(&message->body)) {
          EXPECT_EQ(pose->clip_time, 0.0);
          ++poses;
        } else {
          ASSERT_TRUE(std::holds_alternative<protocol::Unsubscribed>(message->body))
              << error_of(*message).text;
          ended = true;
        }
      }
      EXPECT_GE(poses, 1);
      EXPECT_EQ(ended, !repeat) << "a one-frame stream without repeat ends at once";
      if (repeat) {
        client.send(id + 1, protocol::Unsubscribe{subscription});
        EXPECT_TRUE(
            std::holds_alternative<protocol::Unsubscribed>(client.expect_reply(id + 1).body));
      }
      id += 2;
    }
  }
  protocol::Subscribe loop;
  loop.clip = "one";
  loop.mode = protocol::QueryMode::loop;
  client.send(id, loop);
  EXPECT_EQ(error_of(client.expect_reply(id++)).code, ErrorCode::unsupported);

  client.send(id, protocol::StatsRequest{});
  const auto stats = std::get<protocol::StatsReply>(client.expect_reply(id).body);
  std::map<std::string, std::uint64_t> clip_stats;
  for (const auto& entry : stats.entries)
    if (entry.key.starts_with("clip.one."))
      if (const auto* value = std::get_if<std::uint64_t>(&entry.value))
        clip_stats[entry.key] = *value;
  EXPECT_EQ(clip_stats,
            (std::map<std::string, std::uint64_t>{
                {"clip.one.bones", 4}, {"clip.one.duration_ms", 0}, {"clip.one.frames", 1}}));
}

TEST_F(DaemonLoad, FifoClipFileFailsStartupWithoutBlocking) {
  write("mini.asf", kMiniAsf);
  ASSERT_EQ(::mkfifo((dir_ / "fifo.amc").c_str(), 0600), 0) << std::strerror(errno);
  // Before: open() waited for a writer forever.
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--clip",
                        "f=" + (dir_ / "mini.asf").string() + ":" + (dir_ / "fifo.amc").string()},
                       false);
  EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(20)), 1);
}

TEST_F(DaemonLoad, FifosOnReloadAreRefusedAndShutdownStillExits) {
  write("mini.asf", kMiniAsf);
  write("two.amc", kMiniAmc);
  ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0600), 0) << std::strerror(errno);
  const std::string good =
      "[[clip]]\nname = \"two\"\nskeleton = \"mini.asf\"\nmotion = \"two.amc\"\n";
  write_config(good);
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", config_path()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  // The motion, the skeleton, the retarget target, and the config file itself as a FIFO. Before:
  // the reload's worker blocked in open(), RELOAD was never answered and SIGTERM hung.
  const std::vector<std::string> configs{
      "[[clip]]\nname = \"two\"\nskeleton = \"mini.asf\"\nmotion = \"fifo\"\n",
      "[[clip]]\nname = \"two\"\nskeleton = \"fifo\"\nmotion = \"two.amc\"\n",
      good + "retarget = \"fifo\"\n"};
  std::uint32_t id = 2;
  for (const std::string& config : configs) {
    write_config(config);
    client.send(id, protocol::Reload{});
    const protocol::Error error = error_of(client.expect_reply(id++, std::chrono::seconds(10)));
    EXPECT_EQ(error.code, ErrorCode::invalid_argument);
    EXPECT_NE(error.text.find("it is a FIFO"), std::string::npos) << error.text;
  }
  std::filesystem::remove(dir_ / "mocapd.toml");
  ASSERT_EQ(::mkfifo((dir_ / "mocapd.toml").c_str(), 0600), 0) << std::strerror(errno);
  client.send(id, protocol::Reload{});
  const protocol::Error error = error_of(client.expect_reply(id++, std::chrono::seconds(10)));
  EXPECT_NE(error.text.find("mocapd.toml: config file: cannot read file: it is a FIFO"),
            std::string::npos)
      << error.text;
  EXPECT_EQ(clip_names(client, id++), std::vector<std::string>{"two"});
  daemon.signal(SIGHUP);  // the same reload from the signal, on the same worker pool
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(10)), 0);
}

TEST_F(DaemonLoad, ReloadWithoutClipsKeepsTheServedClips) {
  write("mini.asf", kMiniAsf);
  write("two.amc", kMiniAmc);
  write_config("[[clip]]\nname = \"two\"\nskeleton = \"mini.asf\"\nmotion = \"two.amc\"\n");
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", config_path()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  // Before: an emptied config replaced every clip with the demo clip.
  std::uint32_t id = 2;
  for (const char* config : {"", "[log]\nlevel = \"warn\"\n"}) {
    write_config(config);
    client.send(id, protocol::Reload{});
    const protocol::Error error = error_of(client.expect_reply(id++));
    EXPECT_EQ(error.code, ErrorCode::invalid_argument);
    EXPECT_NE(error.text.find("declares no [[clip]]"), std::string::npos) << error.text;
    EXPECT_NE(error.text.find("still serving the previous 1 clip(s)"), std::string::npos)
        << error.text;
    EXPECT_EQ(clip_names(client, id++), std::vector<std::string>{"two"});
  }
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(clip_names(client, id++), std::vector<std::string>{"two"});
}

TEST_F(DaemonLoad, ClipFlagNamesThatCannotBeServedAreUsageErrors) {
  write("mini.asf", kMiniAsf);
  write("two.amc", kMiniAmc);
  const std::string files = "=" + (dir_ / "mini.asf").string() + ":" + (dir_ / "two.amc").string();
  // Before: both started, and then LIST_CLIPS and STATS failed for every client.
  for (const std::string& name : {std::string("bad\xc3("), std::string(70000, 'n')}) {
    DaemonProcess daemon({"--listen", "127.0.0.1:0", "--clip", name + files}, false);
    EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(10)), 2) << name.substr(0, 10);
  }
}

}  // namespace
}  // namespace mocap::test
