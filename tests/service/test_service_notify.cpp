// mocapd under a service manager (Type=notify, docs/server.md "Running as a service"): the real
// daemon with NOTIFY_SOCKET naming a datagram socket the test reads, checked for READY=1 after
// the listeners open, STATUS= text, RELOADING=1 / READY=1 around SIGHUP, WATCHDOG=1 pings and
// STOPPING=1 on SIGTERM.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <csignal>
#include <fstream>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"
#include "service_notifier.hpp"
#include "service_process.hpp"

namespace mocap::test {
namespace {

using namespace std::chrono_literals;

#if !MOCAP_SYSTEMD_ENABLED
#define SKIP_WITHOUT_SYSTEMD() GTEST_SKIP() << "mocapd built with MOCAP_SYSTEMD=OFF: no sd_notify"
#else
#define SKIP_WITHOUT_SYSTEMD() (void)0
#endif

// A TCP connection to "127.0.0.1:PORT" (as --port-file writes it); -1 when refused.
int connect_to(const std::string& endpoint) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port =
      htons(static_cast<std::uint16_t>(std::stoi(endpoint.substr(endpoint.rfind(':') + 1))));
  ::inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0) return fd;
  ::close(fd);
  return -1;
}

// Synthetic clip files and a config serving `clips` of them.
class ClipConfig {
 public:
  explicit ClipConfig(const std::filesystem::path& dir) : dir_(dir) {
    const motion::AsfSkeleton skeleton = motion::make_synthetic_skeleton();
    std::ofstream(dir_ / "synth.asf") << motion::write_asf(skeleton);
    std::ofstream(dir_ / "run.amc") << motion::write_amc(
        motion::make_synthetic_motion(skeleton, motion::SynthKind::run, 0.5, 60.0), skeleton);
  }
  std::filesystem::path path() const { return dir_ / "mocapd.toml"; }
  void serve(int clips) const {
    std::ofstream out(path(), std::ios::trunc);
    out << "[server]\nlisten = [\"127.0.0.1:0\"]\n";
    for (int i = 0; i < clips; ++i)
      out << "\n[[clip]]\nname = \"run" << i
          << "\"\nskeleton = \"synth.asf\"\nmotion = \"run.amc\"\nfps = 60.0\nloop = \"off\"\n";
  }

 private:
  std::filesystem::path dir_;
};

struct NotifiedDaemon {
  std::filesystem::path dir = make_service_temp_dir();
  NotifySocket socket{dir / "notify"};
  std::optional<ServiceProcess> daemon;

  explicit NotifiedDaemon(std::vector<std::string> args,
                          std::map<std::string, std::string> environment = {},
                          bool watchdog_pid_is_child = false) {
    args.insert(args.end(), {"--port-file", (dir / "endpoints").string()});
    environment["NOTIFY_SOCKET"] = socket.path().string();
    daemon.emplace(MOCAPD_PATH, ServiceLaunch{.args = std::move(args),
                                              .environment = std::move(environment),
                                              .watchdog_pid_is_child = watchdog_pid_is_child});
  }
  ~NotifiedDaemon() {
    daemon.reset();
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
  std::string endpoint() const {
    std::ifstream in(dir / "endpoints");
    std::string line;
    std::getline(in, line);
    return line;
  }
};

TEST(ServiceStatusText, CountsClipsClientsAndStreams) {
  EXPECT_EQ(daemon::service_status_text({.clips = 1, .clients = 0, .streams = 0}, std::nullopt),
            "serving 1 clip to 0 clients, 0 streams");
  EXPECT_EQ(daemon::service_status_text({.clips = 3, .clients = 1, .streams = 2}, std::nullopt),
            "serving 3 clips to 1 client, 2 streams");
}

TEST(ServiceStatusText, ReloadFailureIsOneShortLine) {
  const std::string text = daemon::service_status_text({.clips = 2, .clients = 0, .streams = 1},
                                                       "a.toml:3:1: bad\nsecond line");
  EXPECT_EQ(text, "serving 2 clips to 0 clients, 1 stream; last reload failed: a.toml:3:1: bad");
  const std::string cut =
      daemon::service_status_text({.clips = 1}, std::string(1000, 'x') + "\nmore");
  EXPECT_EQ(cut.find('\n'), std::string::npos);
  EXPECT_LT(cut.size(), 250u);
  EXPECT_TRUE(cut.ends_with("...")) << cut;
}

TEST(ServiceNotify, ReadyOnlyOnceTheListenersAcceptWithStatus) {
  SKIP_WITHOUT_SYSTEMD();
  NotifiedDaemon service({"--listen", "127.0.0.1:0"});
  const Notification ready = service.socket.wait_for("READY");
  EXPECT_EQ(ready.get("READY"), "1");
  // READY=1 promises a served daemon: the endpoint is written and accepts right away.
  const std::string endpoint = service.endpoint();
  ASSERT_FALSE(endpoint.empty()) << "READY=1 before the port file was written";
  const int client = connect_to(endpoint);
  ASSERT_GE(client, 0) << "READY=1 but " << endpoint << " refuses connections";
  EXPECT_EQ(ready.get("STATUS"), "serving 1 clip to 0 clients, 0 streams");

  // The status follows the clients (refreshed every ServiceNotifier::kStatusPeriod).
  const Notification connected = service.socket.wait_for("STATUS", 5s);
  EXPECT_EQ(connected.get("STATUS"), "serving 1 clip to 1 client, 0 streams");
  EXPECT_FALSE(connected.has("READY"));
  ::close(client);
  EXPECT_EQ(service.socket.wait_for("STATUS", 5s).get("STATUS"),
            "serving 1 clip to 0 clients, 0 streams");
}

TEST(ServiceNotify, SighupIsReloadingThenReadyWithTheNewClips) {
  SKIP_WITHOUT_SYSTEMD();
  const std::filesystem::path files = make_service_temp_dir();
  const ClipConfig config(files);
  config.serve(1);
  NotifiedDaemon service({"--config", config.path().string()});
  EXPECT_EQ(service.socket.wait_for("READY").get("STATUS"),
            "serving 1 clip to 0 clients, 0 streams");

  config.serve(2);
  const std::uint64_t before_us = monotonic_us();
  service.daemon->signal(SIGHUP);
  const Notification reloading = service.socket.wait_for("RELOADING");
  const std::uint64_t after_us = monotonic_us();
  EXPECT_EQ(reloading.get("RELOADING"), "1");
  EXPECT_FALSE(reloading.has("READY"));
  // systemd >= 253 takes a reload as begun only with MONOTONIC_USEC, CLOCK_MONOTONIC in us.
  ASSERT_TRUE(reloading.has("MONOTONIC_USEC")) << reloading.text;
  const std::uint64_t stamp = std::stoull(reloading.get("MONOTONIC_USEC"));
  EXPECT_GE(stamp, before_us);
  EXPECT_LE(stamp, after_us);
  const Notification reloaded = service.socket.wait_for("READY");
  EXPECT_EQ(reloaded.get("STATUS"), "serving 2 clips to 0 clients, 0 streams");

  // A failed reload keeps the old clips, ends the reload all the same, and says why.
  { std::ofstream(config.path(), std::ios::trunc) << "[server]\nlisten = [\"127.0.0.1:0\"]\n"; }
  service.daemon->signal(SIGHUP);
  EXPECT_TRUE(service.socket.wait_for("RELOADING").has("MONOTONIC_USEC"));
  const std::string failed = service.socket.wait_for("READY").get("STATUS");
  EXPECT_TRUE(failed.starts_with("serving 2 clips to 0 clients, 0 streams; last reload failed: "))
      << failed;
  EXPECT_NE(failed.find("declares no [[clip]]"), std::string::npos) << failed;

  service.daemon->signal(SIGTERM);
  EXPECT_EQ(service.daemon->wait_exit(), 0);
  std::filesystem::remove_all(files);
}

TEST(ServiceNotify, WatchdogPingsAtHalfTheTimeout) {
  SKIP_WITHOUT_SYSTEMD();
  NotifiedDaemon service({"--listen", "127.0.0.1:0"}, {{"WATCHDOG_USEC", "300000"}},
                         /*watchdog_pid_is_child=*/true);
  const Notification ready = service.socket.wait_for("READY");
  const Notification first = service.socket.wait_for("WATCHDOG", 2s);
  EXPECT_EQ(first.get("WATCHDOG"), "1");
  int pings = 1;
  Notification last = first;
  while (last.received - first.received < 1200ms) {
    last = service.socket.wait_for("WATCHDOG", 1s);  // throws when a ping comes too late
    ++pings;
  }
  // Every 150 ms: about 8 in 1.2 s; never as few as one per timeout.
  EXPECT_GE(pings, 6);
  EXPECT_LE(pings, 14);
}

TEST(ServiceNotify, NoWatchdogPingsForAnotherProcess) {
  SKIP_WITHOUT_SYSTEMD();
  // WATCHDOG_PID names the process the manager watches; this one is not it.
  NotifiedDaemon service({"--listen", "127.0.0.1:0"},
                         {{"WATCHDOG_USEC", "200000"}, {"WATCHDOG_PID", "1"}});
  service.socket.wait_for("READY");
  EXPECT_THROW(service.socket.wait_for("WATCHDOG", 800ms), std::runtime_error);
}

TEST(ServiceNotify, SigtermSendsStoppingAndExitsCleanly) {
  SKIP_WITHOUT_SYSTEMD();
  NotifiedDaemon service({"--listen", "127.0.0.1:0"});
  service.socket.wait_for("READY");
  service.daemon->signal(SIGTERM);
  EXPECT_EQ(service.socket.wait_for("STOPPING").get("STOPPING"), "1");
  EXPECT_EQ(service.daemon->wait_exit(), 0) << service.daemon->log();
}

}  // namespace
}  // namespace mocap::test
