// mocapd config parsing: keys, types, defaults and located errors.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <sstream>
#include <string>

#include "config.hpp"
#include "config_test_support.hpp"

namespace mocap::daemon {
namespace {

// Every [server] and [log] setting by key, as text, so that configs compare key by key.
std::map<std::string, std::string> server_settings(const ServerConfig& config) {
  std::string listen;
  for (const std::string& endpoint : config.listen)
    listen += (listen.empty() ? "" : " ") + endpoint;
  const auto number = [](std::uint32_t value) { return std::to_string(value); };
  return {
      {"listen", listen},
      {"auth_token", config.auth_token},
      {"allow_insecure_remote", config.allow_insecure_remote ? "true" : "false"},
      {"max_connections", number(config.max_connections)},
      {"max_connections_per_peer", number(config.max_connections_per_peer)},
      {"max_reply_bytes_per_session", number(config.max_reply_bytes_per_session)},
      {"max_reply_bytes_total", number(config.max_reply_bytes_total)},
      {"max_frame_size", number(config.max_frame_size)},
      {"worker_threads", number(config.worker_threads)},
      {"handshake_timeout_ms", number(config.handshake_timeout_ms)},
      {"idle_timeout_ms", number(config.idle_timeout_ms)},
      {"stream_threads", number(config.stream_threads)},
      {"stream_realtime_priority", number(config.stream_realtime_priority)},
      {"stream_bulk_realtime_priority", number(config.stream_bulk_realtime_priority)},
      {"stream_standby_us", number(config.stream_standby_us)},
      {"stream_spin_us", number(config.stream_spin_us)},
      {"log_level", config.log_level},
      {"anonymous_role", config.access.anonymous_role
                             ? std::string(role_name(*config.access.anonymous_role))
                             : "auto"},
      {"auth_free_failures", number(config.access.auth_free_failures)},
      {"auth_backoff_ms", number(config.access.auth_backoff_ms)},
      {"auth_backoff_max_ms", number(config.access.auth_backoff_max_ms)},
  };
}

// Expects `config` to hold each of `expected` (key -> value as server_settings writes it).
void expect_settings(const ServerConfig& config,
                     const std::map<std::string, std::string>& expected) {
  const std::map<std::string, std::string> actual = server_settings(config);
  for (const auto& [key, value] : expected) {
    const auto found = actual.find(key);
    ASSERT_NE(found, actual.end()) << "no setting " << key;
    EXPECT_EQ(found->second, value) << key;
  }
}

TEST(Config, DefaultsWhenEmpty) {
  const ServerConfig config = parse_config("", "test.toml");
  expect_settings(config, {{"listen", "127.0.0.1:47800"},
                           {"max_frame_size", std::to_string(16u * 1024u * 1024u)},
                           {"worker_threads", "2"},
                           {"stream_threads", "1"},
                           {"stream_realtime_priority", "0"},
                           {"stream_bulk_realtime_priority", "0"},
                           {"stream_standby_us", "0"},
                           {"stream_spin_us", "0"},
                           {"log_level", "info"}});
  EXPECT_TRUE(config.clips.empty());
}

// Every key of [server] and [log], none at its default, and one clip.
constexpr const char* kEveryKey = R"(
[server]
listen = ["127.0.0.1:0", "[::1]:4000", "unix:/tmp/m.sock"]
auth_token = "t0k"
allow_insecure_remote = true
max_connections = 8
max_frame_size = 65536
worker_threads = 3
handshake_timeout_ms = 100
idle_timeout_ms = 2000
stream_threads = 3
stream_realtime_priority = 40
stream_bulk_realtime_priority = 30
stream_standby_us = 250
stream_spin_us = 100
anonymous_role = "none"
auth_free_failures = 5
auth_backoff_ms = 20
auth_backoff_max_ms = 400

[log]
level = "debug"

[[clip]]
name = "run"
skeleton = "09.asf"
motion = "/abs/09_06.amc"
fps = 60
)";

TEST(Config, ReadsEveryKey) {
  const ServerConfig config = parse_config(kEveryKey, "test.toml", "/base");
  expect_settings(config, {{"listen", "127.0.0.1:0 [::1]:4000 unix:/tmp/m.sock"},
                           {"auth_token", "t0k"},
                           {"allow_insecure_remote", "true"},
                           {"max_connections", "8"},
                           {"max_frame_size", "65536"},
                           {"worker_threads", "3"},
                           {"handshake_timeout_ms", "100"},
                           {"idle_timeout_ms", "2000"},
                           {"stream_threads", "3"},
                           {"stream_realtime_priority", "40"},
                           {"stream_bulk_realtime_priority", "30"},
                           {"stream_standby_us", "250"},
                           {"stream_spin_us", "100"},
                           {"anonymous_role", "none"},
                           {"auth_free_failures", "5"},
                           {"auth_backoff_ms", "20"},
                           {"auth_backoff_max_ms", "400"},
                           {"log_level", "debug"}});
  ASSERT_EQ(config.clips.size(), 1u);
  EXPECT_EQ(config.clips[0].skeleton, std::filesystem::path("/base/09.asf"));
  EXPECT_EQ(config.clips[0].motion, std::filesystem::path("/abs/09_06.amc"));
  EXPECT_EQ(config.clips[0].fps, 60.0);
}

TEST(Config, ReferenceFileHasEveryKeyAtItsDefault) {
  const std::filesystem::path path = MOCAP_REFERENCE_CONFIG_PATH;
  const std::string text = reference_config_text();
  ASSERT_FALSE(text.empty());
  // Every [server] and [log] key is there, uncommented.
  std::istringstream keys(kEveryKey);
  std::string section;
  for (std::string line; std::getline(keys, line);) {
    if (line.starts_with("[")) section = line;
    const auto equals = line.find(" = ");
    if (equals == std::string::npos || (section != "[server]" && section != "[log]")) continue;
    EXPECT_NE(text.find("\n" + line.substr(0, equals + 3)), std::string::npos)
        << path.filename().string() << " lacks " << section << " " << line.substr(0, equals);
  }
  // And each one states the default.
  const ServerConfig reference = parse_config(text, path.string());
  const ServerConfig defaults = parse_config("", "empty.toml");
  expect_settings(reference, server_settings(defaults));
  EXPECT_TRUE(reference.clips.empty());
  EXPECT_FALSE(reference.rig.has_value());
}

TEST(Config, ReadsTheTlsTable) {
  const ServerConfig config = parse_config(R"([server]
listen = ["tls://0.0.0.0:0", "unix:/tmp/m.sock"]
[server.tls]
certificate = "tls/server.pem"
private_key = "/keys/server.key"
client_ca = "tls/ca.pem"
require_client_cert = true
min_version = "1.3"
)",
                                           "test.toml", "/base");
  ASSERT_TRUE(config.tls.has_value());
  const TlsSettings& tls = *config.tls;
  EXPECT_EQ(tls.certificate, std::filesystem::path("/base/tls/server.pem"));
  EXPECT_EQ(tls.private_key, std::filesystem::path("/keys/server.key"));
  EXPECT_EQ(tls.client_ca, std::filesystem::path("/base/tls/ca.pem"));
  EXPECT_TRUE(tls.require_client_cert);
  EXPECT_EQ(tls.min_version, "1.3");
  // Errors about a file name the key and where it was set.
  EXPECT_EQ(tls.certificate_origin, "test.toml:4:15: server.tls.certificate");
  EXPECT_EQ(tls.private_key_origin, "test.toml:5:15: server.tls.private_key");
  EXPECT_EQ(tls.client_ca_origin, "test.toml:6:13: server.tls.client_ca");
  EXPECT_EQ(parse_endpoint(config.listen[0]).tls, true);
  EXPECT_FALSE(parse_config("", "test.toml").tls.has_value());
  EXPECT_FALSE(parse_config("", "test.toml").allow_insecure_remote);
}

TEST(Config, TlsTableErrorsNameTheKey) {
  const std::string both = "certificate = \"c.pem\"\nprivate_key = \"k.pem\"\n";
  EXPECT_EQ(error_of("[server.tls]\nprivate_key = \"k.pem\"\n"),
            "test.toml:1:1: server.tls.certificate: missing (a [server.tls] table needs "
            "certificate and private_key)");
  EXPECT_EQ(error_of("[server.tls]\ncertificate = \"c.pem\"\n"),
            "test.toml:1:1: server.tls.private_key: missing (a [server.tls] table needs "
            "certificate and private_key)");
  EXPECT_EQ(error_of("[server.tls]\n" + both + "require_client_cert = true\n"),
            "test.toml:1:1: server.tls.client_ca: missing: require_client_cert = true needs the "
            "CA to check them with");
  EXPECT_NE(error_of("[server.tls]\n" + both + "min_version = \"1.1\"\n")
                .find("test.toml:4:15: server.tls.min_version: "),
            std::string::npos);
  EXPECT_EQ(error_of("[server.tls]\n" + both + "ciphers = \"ALL\"\n"),
            "test.toml:4:11: server.tls.ciphers: unknown key");
  EXPECT_EQ(error_of("[server.tls]\ncertificate = \"\"\n"),
            "test.toml:2:15: server.tls.certificate: must name a PEM file");
  EXPECT_EQ(error_of("[server]\ntls = 3\n"),
            "test.toml:2:7: server.tls: expected a table, got integer");
  EXPECT_NE(error_of("[server]\nlisten = [\"tls://unix:/x\"]\n").find("TLS runs over TCP only"),
            std::string::npos);
}

TEST(Config, ReferenceFileDocumentsEveryTlsKeyAtItsDefault) {
  // The commented-out [server.tls] block, uncommented, parses and states every default.
  std::istringstream reference(reference_config_text());
  std::string block;
  bool inside = false;
  for (std::string line; std::getline(reference, line);) {
    if (line == "# [server.tls]") inside = true;
    if (!inside) continue;
    if (!line.starts_with("# ")) break;
    block += line.substr(2) + "\n";
  }
  ASSERT_FALSE(block.empty()) << "the reference config has no \"# [server.tls]\" block";
  for (const char* key : {"certificate = ", "private_key = ", "client_ca = ",
                          "require_client_cert = ", "min_version = "})
    EXPECT_NE(block.find(std::string("\n") + key), std::string::npos) << "it lacks " << key;
  const ServerConfig config = parse_config(block, "reference.toml", "/etc/mocapd");
  ASSERT_TRUE(config.tls.has_value());
  const TlsSettings defaults;
  EXPECT_EQ(config.tls->client_ca, defaults.client_ca);
  EXPECT_EQ(config.tls->require_client_cert, defaults.require_client_cert);
  EXPECT_EQ(config.tls->min_version, defaults.min_version);
}

TEST(Config, UnknownKeysAreErrorsWithTheirLine) {
  EXPECT_EQ(error_of("[server]\nmax_connections = 4\nworker_thread = 2\n"),
            "test.toml:3:17: server.worker_thread: unknown key");
  EXPECT_EQ(
      error_of("[serve]\n"),
      "test.toml:1:1: serve: unknown key (expected [server], [log], [library], [rig], [[clip]], "
      "[[osc]] or [[dds]])");
  EXPECT_NE(error_of("[[clip]]\nname = \"a\"\nskeleton = \"a\"\nmotion = \"b\"\nfsp = 3\n")
                .find("test.toml:5:7: clip[0].fsp: unknown key"),
            std::string::npos);
}

TEST(Config, WrongTypesAndRangesNameTheKey) {
  EXPECT_EQ(error_of("[server]\nworker_threads = \"two\"\n"),
            "test.toml:2:18: server.worker_threads: expected an integer, got string");
  EXPECT_EQ(error_of("[server]\nmax_frame_size = 10\n"),
            "test.toml:2:18: server.max_frame_size: must be in 1024..16777216, got 10");
  EXPECT_EQ(error_of("[server]\nstream_threads = 0\n"),
            "test.toml:2:18: server.stream_threads: must be in 1..64, got 0");
  EXPECT_EQ(error_of("[server]\nstream_realtime_priority = 100\n"),
            "test.toml:2:28: server.stream_realtime_priority: must be in 0..99, got 100");
  EXPECT_EQ(error_of("[server]\nstream_bulk_realtime_priority = -1\n"),
            "test.toml:2:33: server.stream_bulk_realtime_priority: must be in 0..99, got -1");
  EXPECT_EQ(error_of("[server]\nstream_standby_us = 100001\n"),
            "test.toml:2:21: server.stream_standby_us: must be in 0..100000, got 100001");
  EXPECT_EQ(error_of("[server]\nstream_spin_us = 1001\n"),
            "test.toml:2:18: server.stream_spin_us: must be in 0..1000, got 1001");
  EXPECT_EQ(error_of("[server]\nlisten = \"127.0.0.1:1\"\n"),
            "test.toml:2:10: server.listen: expected an array of strings, got string");
  EXPECT_NE(error_of("[server]\nlisten = [\"127.0.0.1:99999\"]\n")
                .find("test.toml:2:11: "
                      "server.listen[0]"),
            std::string::npos);
  EXPECT_NE(error_of("[log]\nlevel = \"loud\"\n").find("test.toml:2:9: log.level: must be one of"),
            std::string::npos);
  EXPECT_NE(error_of("[[clip]]\nname = \"a\"\nskeleton = \"a\"\nmotion = \"b\"\nfps = -5\n")
                .find("test.toml:5:7: clip[0].fps: must be finite and > 0"),
            std::string::npos);
}

TEST(Config, ClipsNeedAllFilesAndUniqueNames) {
  EXPECT_NE(error_of("[[clip]]\nname = \"a\"\nmotion = \"b\"\n").find("clip[0].skeleton: missing"),
            std::string::npos);
  const std::string duplicate =
      "[[clip]]\nname = \"a\"\nskeleton = \"s\"\nmotion = \"m\"\n"
      "[[clip]]\nname = \"a\"\nskeleton = \"s\"\nmotion = \"m\"\n";
  EXPECT_NE(error_of(duplicate).find("duplicate clip name \"a\""), std::string::npos);
}

TEST(Config, SyntaxErrorsCarryLineAndColumn) {
  const std::string error = error_of("[server]\nmax_connections = = 3\n");
  EXPECT_EQ(error.rfind("test.toml:2:", 0), 0u) << error;
}

TEST(Config, LoadsFilesAndResolvesRelativePaths) {
  const auto dir = std::filesystem::temp_directory_path() / "mocapd-config-test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "m.toml") << "[[clip]]\nname = \"x\"\nskeleton = \"s.asf\"\nmotion = "
                                   "\"sub/m.amc\"\n";
  const ServerConfig config = load_config_file(dir / "m.toml");
  ASSERT_EQ(config.clips.size(), 1u);
  EXPECT_EQ(config.clips[0].motion, dir / "sub/m.amc");
  EXPECT_THROW(load_config_file(dir / "absent.toml"), ConfigError);
  std::filesystem::remove_all(dir);
}

TEST(Config, ClipNamesMustFitEveryStatsKey) {
  // clip.NAME.duration_ms must fit a 65535-byte str: names up to 65518 bytes.
  const auto config_with_name = [](std::size_t bytes) {
    return "[[clip]]\nname = \"" + std::string(bytes, 'n') +
           "\"\nskeleton = \"s.asf\"\nmotion = \"m.amc\"\n";
  };
  EXPECT_EQ(parse_config(config_with_name(kMaxClipNameBytes), "test.toml").clips.at(0).name.size(),
            65518u);
  const std::string error = error_of(config_with_name(65530));
  EXPECT_EQ(error.rfind("test.toml:2:8: clip[0].name: is 65530 bytes long; at most 65518", 0), 0u)
      << error.substr(0, 200);
}

TEST(Config, ConfigFileMustBeARegularFile) {
  const auto dir = std::filesystem::temp_directory_path() / "mocapd-config-fifo-test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path fifo = dir / "mocapd.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  // Opening a FIFO for reading waits for a writer unless it is opened non-blocking; if it
  // blocks, the write end is opened after 10 s to release it, and the test fails.
  auto loading = std::async(std::launch::async, [&] {
    try {
      load_config_file(fifo);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  });
  if (loading.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << "load_config_file blocked on a FIFO";
    const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) ::close(writer);
  }
  EXPECT_EQ(loading.get(), fifo.string() +
                               ": config file: cannot read file: it is a FIFO; clips and configs "
                               "must be regular files");
  std::filesystem::remove_all(dir);
}

TEST(ClipFlag, NamesMustBeUtf8AndFitEveryStatsKey) {
  try {
    parse_clip_flag("bad\xff\x01=a.asf:b.amc");
    ADD_FAILURE() << "accepted a name that is not UTF-8";
  } catch (const ConfigError& e) {
    // The flag is quoted with its bytes escaped, so the message itself is valid UTF-8.
    EXPECT_EQ(std::string(e.what()),
              "--clip \"bad\\xff\\x01=a.asf:b.amc\": NAME is not valid UTF-8 (byte 4 of the "
              "name, 0xff) (expected NAME=SKEL.asf:MOTION.amc[@fps][>DST.asf] or "
              "NAME=MOTION.bvh[>DST.asf])");
  }
  try {
    parse_clip_flag(std::string(70000, 'n') + "=a.asf:b.amc");
    ADD_FAILURE() << "accepted a 70000-byte name";
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("NAME is 70000 bytes long; at most 65518"), std::string::npos);
    EXPECT_LT(message.size(), 1500u) << "the flag is quoted in full";
  }
  EXPECT_EQ(parse_clip_flag(std::string(kMaxClipNameBytes, 'n') + "=a.asf:b.amc").name.size(),
            kMaxClipNameBytes);
  EXPECT_EQ(parse_clip_flag("l\xc3\xa4uft=a.asf:b.amc").name, "l\xc3\xa4uft");
}

TEST(ClipNames, ProblemsAndPrintableText) {
  EXPECT_EQ(clip_name_problem("walk"), std::nullopt);
  EXPECT_EQ(clip_name_problem(""), "must not be empty");
  for (const char* bad : {"\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "ab\xe2\x82"})
    EXPECT_NE(clip_name_problem(bad), std::nullopt) << bad;
  EXPECT_EQ(printable_text("a\tb\xff\xc3\xa4"), "a\\x09b\\xff\xc3\xa4");
}

TEST(ClipFlag, ParsesNameFilesAndRate) {
  const ClipSpec clip = parse_clip_flag("run=data/09.asf:data/09_06.amc@60");
  EXPECT_EQ(clip.name, "run");
  EXPECT_EQ(clip.skeleton, std::filesystem::path("data/09.asf"));
  EXPECT_EQ(clip.motion, std::filesystem::path("data/09_06.amc"));
  EXPECT_EQ(clip.fps, 60.0);
  EXPECT_EQ(parse_clip_flag("a=x.asf:y.amc").fps, 120.0);
  EXPECT_THROW(parse_clip_flag("x.asf:y.amc"), ConfigError);
  EXPECT_THROW(parse_clip_flag("a=x.asf"), ConfigError);
  EXPECT_THROW(parse_clip_flag("a=x.asf:y.amc@fast"), ConfigError);
  EXPECT_THROW(parse_clip_flag("a=x.asf:y.amc@0"), ConfigError);
}

TEST(ClipFlag, TakesARetargetSkeletonAfterTheRate) {
  const ClipSpec clip = parse_clip_flag("walk=s.asf:m.amc@60>short.asf");
  EXPECT_EQ(clip.motion, std::filesystem::path("m.amc"));
  EXPECT_EQ(clip.fps, 60.0);
  EXPECT_EQ(clip.retarget, std::filesystem::path("short.asf"));
  EXPECT_EQ(parse_clip_flag("walk=s.asf:m.amc>short.asf").fps, 120.0);
  EXPECT_TRUE(parse_clip_flag("walk=s.asf:m.amc").retarget.empty());
  EXPECT_THROW(parse_clip_flag("walk=s.asf:m.amc>"), ConfigError);
}

TEST(Config, RetargetFloorNeedsRetargetAndABoolean) {
  const std::string clip = "[[clip]]\nname = \"w\"\nskeleton = \"s.asf\"\nmotion = \"w.amc\"\n";
  const ServerConfig on =
      parse_config(clip + "retarget = \"short.asf\"\nretarget_floor = true\n", "test.toml");
  ASSERT_EQ(on.clips.size(), 1u);
  EXPECT_TRUE(on.clips[0].retarget_floor);
  EXPECT_FALSE(
      parse_config(clip + "retarget = \"short.asf\"\n", "test.toml").clips[0].retarget_floor);
  // Before or after `retarget`, the key is located; without it, it is refused.
  EXPECT_EQ(error_of(clip + "retarget_floor = true\n"),
            "test.toml:5:18: clip[0].retarget_floor: needs `retarget` (the floor constraint is "
            "part of retargeting onto another skeleton)");
  EXPECT_EQ(error_of(clip + "retarget_floor = \"yes\"\nretarget = \"short.asf\"\n"),
            "test.toml:5:18: clip[0].retarget_floor: expected a boolean, got string");
  EXPECT_EQ(error_of(clip + "retarget = \"short.asf\"\nretarget_floor = 1\n"),
            "test.toml:6:18: clip[0].retarget_floor: expected a boolean, got integer");
}

TEST(Config, ReferenceFileDocumentsEveryClipKeyAtItsDefault) {
  // The commented-out [[clip]] block, uncommented, parses; its optional keys state the defaults.
  const std::string block = reference_block("clip");
  for (const char* key : {"name = ", "skeleton = ", "motion = ", "fps = ", "fit_tolerance = ",
                          "loop = ", "retarget = ", "retarget_floor = "})
    EXPECT_NE(block.find(std::string("\n") + key), std::string::npos) << "it lacks " << key;
  const ServerConfig config = parse_config(block, "reference.toml", "/etc/mocapd");
  ASSERT_EQ(config.clips.size(), 1u);
  const ClipSpec defaults;
  EXPECT_EQ(config.clips[0].fps, defaults.fps);
  EXPECT_EQ(config.clips[0].fit_tolerance, defaults.fit_tolerance);
  EXPECT_EQ(config.clips[0].loop.kind, defaults.loop.kind);
  EXPECT_EQ(config.clips[0].retarget_floor, defaults.retarget_floor);
}

TEST(ClipFlag, OverridesConfigClipsByName) {
  std::vector<ClipSpec> clips{{"a", "1.asf", "1.amc", 120.0, ""},
                              {"b", "2.asf", "2.amc", 120.0, ""}};
  merge_clips(clips, {{"b", "3.asf", "3.amc", 60.0, ""}, {"c", "4.asf", "4.amc", 120.0, ""}});
  ASSERT_EQ(clips.size(), 3u);
  EXPECT_EQ(clips[1].skeleton, std::filesystem::path("3.asf"));
  EXPECT_EQ(clips[2].name, "c");
}

TEST(Endpoint, ParsesTcpV4V6AndUnix) {
  auto v4 = parse_endpoint("127.0.0.1:47800");
  EXPECT_EQ(v4.kind, EndpointSpec::Kind::tcp);
  EXPECT_EQ(v4.host, "127.0.0.1");
  EXPECT_EQ(v4.port, 47800);
  auto v6 = parse_endpoint("[::1]:0");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 0);
  auto local = parse_endpoint("unix:/tmp/x.sock");
  EXPECT_EQ(local.kind, EndpointSpec::Kind::unix_socket);
  EXPECT_EQ(local.path, "/tmp/x.sock");
  EXPECT_THROW(parse_endpoint("localhost"), ConfigError);
  EXPECT_THROW(parse_endpoint("127.0.0.1:70000"), ConfigError);
  EXPECT_THROW(parse_endpoint("[::1]4000"), ConfigError);
  EXPECT_THROW(parse_endpoint("unix:"), ConfigError);
}

}  // namespace
}  // namespace mocap::daemon
