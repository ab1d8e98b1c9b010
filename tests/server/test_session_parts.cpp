// The parts a session delegates to, in-process: the token check (authorization.hpp) and the
// STATS_REPLY assembly (stats_reply.hpp). The daemon tests check the same answers over sockets.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "authorization.hpp"
#include "clip_store.hpp"
#include "server_name.hpp"
#include "stats_reply.hpp"

namespace mocap::daemon {
namespace {

using protocol::MessageType;
using protocol::RigCommand;

TEST(SessionAuthorization, AnyTokenOpensAServerWithoutOne) {
  EXPECT_TRUE(token_accepted("", ""));
  EXPECT_TRUE(token_accepted("", "anything"));
}

TEST(SessionAuthorization, OnlyTheConfiguredTokenOpensAServerWithOne) {
  EXPECT_TRUE(token_accepted("s3cret", "s3cret"));
  EXPECT_FALSE(token_accepted("s3cret", ""));
  EXPECT_FALSE(token_accepted("s3cret", "s3cre"));
  EXPECT_FALSE(token_accepted("s3cret", "s3cret "));
  EXPECT_FALSE(token_accepted("s3cret", "S3CRET"));
}

TEST(SessionAuthorization, EveryRigCommandButEstopNeedsTheToken) {
  EXPECT_FALSE(rig_command_needs_token(RigCommand::estop));
  for (const RigCommand command : {RigCommand::arm, RigCommand::disarm, RigCommand::start,
                                   RigCommand::stop, RigCommand::seek, RigCommand::select})
    EXPECT_TRUE(rig_command_needs_token(command)) << protocol::rig_command_name(command);
}

TEST(SessionAuthorization, RefusalNamesTheTokenFieldOfTheRequest) {
  EXPECT_EQ(token_refusal_text(MessageType::reload), "RELOAD.token: missing or wrong auth token");
  EXPECT_EQ(token_refusal_text(MessageType::rig_control),
            "RIG_CONTROL.token: missing or wrong auth token");
  EXPECT_EQ(token_refusal_text(MessageType::rig_playback),
            "RIG_PLAYBACK.token: missing or wrong auth token");
}

std::vector<std::string> keys_of(const protocol::StatsReply& reply) {
  std::vector<std::string> keys;
  for (const auto& entry : reply.entries) keys.push_back(entry.key);
  return keys;
}

const protocol::StatEntry& entry_named(const protocol::StatsReply& reply, const std::string& key) {
  const auto it = std::find_if(reply.entries.begin(), reply.entries.end(),
                               [&](const protocol::StatEntry& entry) { return entry.key == key; });
  if (it == reply.entries.end()) throw std::runtime_error("no STATS entry " + key);
  return *it;
}

TEST(StatsReplyParts, ServerKeysInOrderThenTheClipsWithoutARig) {
  ServerStats counters;
  counters.connections_total = 7;
  counters.requests = 42;
  counters.reload_failures = 3;
  const ClipSet clips({make_demo_clip()});
  const protocol::StatsReply reply =
      build_stats_reply({.counters = counters,
                         .started_at = std::chrono::steady_clock::now() - std::chrono::seconds(5),
                         .reply_bytes_held = 1234,
                         .session_subscriptions = 2,
                         .clips = clips,
                         .rig = nullptr});

  const std::vector<std::string> server_keys = {"version",
                                                "uptime_s",
                                                "connections_total",
                                                "connections_active",
                                                "connections_rejected",
                                                "requests",
                                                "errors",
                                                "frames_sent",
                                                "frames_dropped",
                                                "frames_standby",
                                                "frames_caught_up",
                                                "subscriptions_active",
                                                "reloads",
                                                "reload_failures",
                                                "rss_bytes",
                                                "reply_bytes_held",
                                                "session_subscriptions",
                                                "clip_count"};
  const std::vector<std::string> keys = keys_of(reply);
  ASSERT_GT(keys.size(), server_keys.size());
  EXPECT_EQ(std::vector<std::string>(keys.begin(), keys.begin() + server_keys.size()), server_keys);
  for (auto it = keys.begin() + server_keys.size(); it != keys.end(); ++it)
    EXPECT_EQ(it->rfind("clip.demo.", 0), 0u) << *it << ": only clip entries follow clip_count";

  using Value = std::variant<std::uint64_t, std::string>;
  EXPECT_EQ(entry_named(reply, "version").value, Value(std::string(kServerName)));
  EXPECT_EQ(entry_named(reply, "connections_total").value, Value(std::uint64_t{7}));
  EXPECT_EQ(entry_named(reply, "requests").value, Value(std::uint64_t{42}));
  EXPECT_EQ(entry_named(reply, "reload_failures").value, Value(std::uint64_t{3}));
  EXPECT_EQ(entry_named(reply, "reply_bytes_held").value, Value(std::uint64_t{1234}));
  EXPECT_EQ(entry_named(reply, "session_subscriptions").value, Value(std::uint64_t{2}));
  EXPECT_EQ(entry_named(reply, "clip_count").value, Value(std::uint64_t{1}));
  const auto uptime = std::get<std::uint64_t>(entry_named(reply, "uptime_s").value);
  EXPECT_GE(uptime, 5u);
  EXPECT_LT(uptime, 60u);
}

}  // namespace
}  // namespace mocap::daemon
