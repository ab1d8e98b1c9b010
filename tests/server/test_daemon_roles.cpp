// Who may do what (SPEC.md "Roles", docs/server.md "Roles"), against a real mocap::daemon::Server
// run in this process (so its log can be read back) on a loopback port, driving the simulated
// rig: every request from every role, tokens raising a request's role, wrong tokens delayed per
// peer without slowing anyone else, the audit lines, and the config errors.

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <asio/io_context.hpp>
#include <asio/post.hpp>

#include "access_control.hpp"
#include "config.hpp"
#include "config_test_support.hpp"
#include "daemon_harness.hpp"
#include "mocap/net/tls_client.hpp"
#include "server.hpp"

namespace mocap::test {
namespace {

using namespace std::chrono_literals;
using daemon::Role;
using protocol::ErrorCode;
using protocol::MessageType;
using protocol::RigCommand;

constexpr const char* kObserverToken = "observer-secret";
constexpr const char* kOperatorToken = "operator-secret";
constexpr const char* kRigTokenOfRoles = "rig-secret";

// The [server] lines naming one credential of each role.
std::string credential_lines() {
  std::string out;
  for (const auto& [name, token, role] :
       std::vector<std::array<std::string, 3>>{{"watcher", kObserverToken, "observer"},
                                               {"desk", kOperatorToken, "operator"},
                                               {"rigger", kRigTokenOfRoles, "rig"}})
    out += "[[server.credentials]]\nname = \"" + name + "\"\ntoken = \"" + token + "\"\nrole = \"" +
           role + "\"\n";
  return out;
}

// The server's log lines, kept by a ring buffer sink installed as spdlog's default logger.
class CapturedLog {
 public:
  CapturedLog() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(8192)) {
    previous_ = spdlog::default_logger();
    auto logger = std::make_shared<spdlog::logger>("mocapd-test", sink_);
    logger->set_level(spdlog::level::info);
    logger->set_pattern("%v");
    spdlog::set_default_logger(std::move(logger));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::vector<std::string> lines_starting(const std::string& prefix) const {
    std::vector<std::string> out;
    for (std::string& line : sink_->last_formatted()) {
      while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
      if (line.starts_with(prefix)) out.push_back(std::move(line));
    }
    return out;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
  std::shared_ptr<spdlog::logger> previous_;
};

// A Server listening on `listen` with `server_lines` in its [server] table (then any
// [[server.credentials]] or [server.tls]; a [rig] on the shared sim rig follows), its
// io_context on a thread of its own.
class InProcessServer {
 public:
  explicit InProcessServer(const std::string& server_lines,
                           const std::string& listen = "127.0.0.1:0") {
    daemon::ServerOptions options;
    options.config =
        daemon::parse_config("[server]\nlisten = [\"" + listen + "\"]\n" + server_lines +
                                 "[rig]\nfile = \"" + std::string(MOCAP_SIM_RIG_PATH) + "\"\n",
                             "roles.toml");
    server_ = std::make_unique<daemon::Server>(io_, std::move(options));
    endpoint_ = server_->start().at(0);
    thread_ = std::thread([this] { io_.run(); });
  }
  ~InProcessServer() {
    asio::post(io_, [this] { server_->shutdown(); });
    thread_.join();
    server_->join_workers();
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  asio::io_context io_{1};
  std::unique_ptr<daemon::Server> server_;
  std::string endpoint_;
  std::thread thread_;
};

std::string describe(const protocol::Message& reply) {
  if (const auto* error = std::get_if<protocol::Error>(&reply.body))
    return "ERROR " + std::to_string(static_cast<int>(error->code)) + ": " + error->text;
  return std::string(protocol::message_type_name(protocol::message_type(reply.body)));
}

bool is_unauthorized(const protocol::Message& reply) {
  const auto* error = std::get_if<protocol::Error>(&reply.body);
  return error != nullptr && error->code == ErrorCode::unauthorized;
}

// One request of the matrix: what is sent, the role it needs, and whether it has a token field
// (only those are judged by their token's role too).
struct MatrixRequest {
  std::string what;
  protocol::Body body;
  Role needed;
  bool carries_token = true;
};

std::vector<MatrixRequest> every_request(const std::string& token) {
  protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
  query.times = {0.0};
  protocol::Subscribe subscribe;
  subscribe.clip = "demo";
  subscribe.mode = protocol::QueryMode::raw;
  subscribe.repeat = true;
  protocol::RigPlayback playback;
  playback.token = token;
  playback.clip = "demo";
  return {
      {"LIST_CLIPS", protocol::ListClips{}, Role::observer, false},
      {"GET_SKELETON", protocol::GetSkeleton{"demo"}, Role::observer, false},
      {"QUERY", query, Role::observer, false},
      {"SUBSCRIBE", subscribe, Role::observer, false},
      {"UNSUBSCRIBE", protocol::Unsubscribe{1}, Role::observer, false},
      {"TIME_REQUEST", protocol::TimeRequest{7}, Role::observer, false},
      {"STATS_REQUEST", protocol::StatsRequest{}, Role::observer, false},
      {"RELOAD", protocol::Reload{token}, Role::operator_},
      {"RIG_PLAYBACK", playback, Role::rig},
      {"RIG_CONTROL arm", protocol::RigControl{token, RigCommand::arm, 0.0}, Role::rig},
      {"RIG_CONTROL start", protocol::RigControl{token, RigCommand::start, 0.0}, Role::rig},
      {"RIG_CONTROL seek", protocol::RigControl{token, RigCommand::seek, 0.5}, Role::rig},
      {"RIG_CONTROL stop", protocol::RigControl{token, RigCommand::stop, 0.0}, Role::rig},
      {"RIG_CONTROL disarm", protocol::RigControl{token, RigCommand::disarm, 0.0}, Role::rig},
      {"RIG_CONTROL estop", protocol::RigControl{token, RigCommand::estop, 0.0}, Role::none},
  };
}

// Sends every request from a session of `session_role` (its anonymous role), each carrying
// `token`, which grants `token_role`; each must be served exactly when the higher of the two
// roles is enough, and refused unauthorized naming the role needed otherwise.
void expect_matrix(Role session_role, const std::string& token, Role token_role) {
  const std::string anonymous(daemon::role_name(session_role));
  InProcessServer server("anonymous_role = \"" + anonymous + "\"\n" + credential_lines());
  Client client(server.endpoint());
  client.handshake();
  std::uint32_t id = 100;
  for (MatrixRequest& request : every_request(token)) {
    const Role held = request.carries_token ? std::max(session_role, token_role) : session_role;
    const std::string context = request.what + " from an " + anonymous +
                                " session with a token of role " +
                                std::string(daemon::role_name(token_role));
    client.send(++id, std::move(request.body));
    const protocol::Message reply = client.expect_reply(id);
    if (held >= request.needed) {
      EXPECT_FALSE(is_unauthorized(reply)) << context << ": " << describe(reply);
      // Requests that cannot fail here are answered in full; a rig command may be refused by
      // the rig's state (e.g. start before a playback), never for the role.
      if (request.needed == Role::observer && request.what != "UNSUBSCRIBE") {
        EXPECT_FALSE(std::holds_alternative<protocol::Error>(reply.body))
            << context << ": " << describe(reply);
      }
    } else {
      ASSERT_TRUE(is_unauthorized(reply)) << context << ": " << describe(reply);
      const std::string& text = std::get<protocol::Error>(reply.body).text;
      const std::string expected = "needs role " + std::string(daemon::role_name(request.needed)) +
                                   "; this session is " + std::string(daemon::role_name(held));
      EXPECT_NE(text.find(expected), std::string::npos) << context << ": " << text;
    }
  }
}

TEST(DaemonRoles, EveryRequestFromEveryRoleIsServedOrRefusedAsTheTableSays) {
  for (Role role : {Role::none, Role::observer, Role::operator_, Role::rig}) {
    SCOPED_TRACE(std::string(daemon::role_name(role)));
    expect_matrix(role, "", Role::none);
  }
}

// Only the requests that carry it: a none session with an observer token still cannot QUERY.
TEST(DaemonRoles, ATokenRaisesItsRequestToTheRoleOfItsCredential) {
  expect_matrix(Role::none, kObserverToken, Role::observer);  // only token-carrying requests
  expect_matrix(Role::observer, kOperatorToken, Role::operator_);
  expect_matrix(Role::observer, kRigTokenOfRoles, Role::rig);
  expect_matrix(Role::operator_, kObserverToken, Role::observer);  // never lowers
}

TEST(DaemonRoles, WrongTokensAreRefusedButEStopIsAcceptedFromEveryone) {
  InProcessServer server("anonymous_role = \"none\"\n" + credential_lines());
  Client client(server.endpoint());
  client.handshake();
  client.send(2, protocol::RigControl{"not-a-token", RigCommand::estop, 0.0});
  EXPECT_TRUE(std::holds_alternative<protocol::RigStatus>(client.expect_reply(2).body));
  client.send(3, protocol::RigControl{"", RigCommand::estop, 0.0});
  EXPECT_TRUE(std::holds_alternative<protocol::RigStatus>(client.expect_reply(3).body));
  client.send(4, protocol::Reload{"not-a-token"});
  const protocol::Message refused = client.expect_reply(4);
  ASSERT_TRUE(is_unauthorized(refused)) << describe(refused);
  EXPECT_EQ(std::get<protocol::Error>(refused.body).text,
            "RELOAD.token: missing or wrong auth token (RELOAD: needs role operator; this "
            "session is none)");
}

// The single [server] auth_token is one credential of role rig; anonymous sessions observe.
TEST(DaemonRoles, TheLegacyAuthTokenIsACredentialOfRoleRig) {
  InProcessServer server("auth_token = \"legacy\"\n");
  Client client(server.endpoint());
  client.handshake();
  client.send(2, protocol::Reload{""});
  EXPECT_TRUE(is_unauthorized(client.expect_reply(2)));
  client.send(3, protocol::Reload{"legacy"});
  // Accepted: the in-process server has no clip source to reload from, so the reload itself
  // fails (invalid_argument), which only an authorized RELOAD gets to.
  const protocol::Message reloaded = client.expect_reply(3);
  ASSERT_TRUE(std::holds_alternative<protocol::Error>(reloaded.body)) << describe(reloaded);
  EXPECT_EQ(std::get<protocol::Error>(reloaded.body).code, ErrorCode::invalid_argument);
  client.send(4, protocol::RigControl{"legacy", RigCommand::arm, 0.0});
  EXPECT_TRUE(std::holds_alternative<protocol::RigStatus>(client.expect_reply(4).body));
  client.send(5, protocol::ListClips{});
  EXPECT_FALSE(std::holds_alternative<protocol::Error>(client.expect_reply(5).body));
}

// ------------------------------------------------------------------------ brute force

// With 3 free failures, then 1 ms doubling to a 2 ms cap, 1000 wrong tokens wait at least
// 1 + 2 * 996 ms in all (docs/server.md "Roles"). Another connection from the same address keeps
// its QUERY answers coming at their usual pace meanwhile.
TEST(DaemonRoles, WrongTokensAreDelayedPerPeerWithoutSlowingOtherSessions) {
  constexpr int kWrongTokens = 1000;
  daemon::AccessSettings settings;
  settings.auth_free_failures = 3;
  settings.auth_backoff_ms = 1;
  settings.auth_backoff_max_ms = 2;
  std::chrono::milliseconds documented{0};
  for (int failure = 1; failure <= kWrongTokens; ++failure)
    documented += daemon::AuthFailureThrottle::delay_of(settings, failure);
  ASSERT_EQ(documented, 1993ms);
  const CapturedLog quiet;  // 1000 refusals logged twice each
  InProcessServer server("auth_free_failures = 3\nauth_backoff_ms = 1\nauth_backoff_max_ms = 2\n" +
                         credential_lines());
  Client attacker(server.endpoint());
  attacker.handshake();
  Client bystander(server.endpoint());
  bystander.handshake();

  std::atomic<bool> attacking{true};
  std::chrono::steady_clock::duration slowest{0};
  int answered = 0;
  std::thread measuring([&] {
    protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
    query.times = {0.0};
    for (std::uint32_t id = 10; attacking; ++id) {
      const auto sent = std::chrono::steady_clock::now();
      bystander.send(id, query);
      const protocol::Message reply = bystander.expect_reply(id);
      slowest = std::max(slowest, std::chrono::steady_clock::now() - sent);
      if (std::holds_alternative<protocol::Poses>(reply.body)) ++answered;
      std::this_thread::sleep_for(2ms);
    }
  });

  const auto started = std::chrono::steady_clock::now();
  // Pipelined: the session holds the rest while a refusal waits.
  std::vector<std::byte> burst;
  for (int i = 0; i < kWrongTokens; ++i)
    protocol::encode(protocol::Message{static_cast<std::uint32_t>(1000 + i),
                                       protocol::Reload{"guess-" + std::to_string(i)}},
                     burst);
  attacker.send_bytes(burst);
  int refused = 0;
  for (int i = 0; i < kWrongTokens; ++i)
    refused += is_unauthorized(attacker.expect_reply(static_cast<std::uint32_t>(1000 + i), 10s));
  const auto took = std::chrono::steady_clock::now() - started;
  attacking = false;
  measuring.join();

  EXPECT_EQ(refused, kWrongTokens);
  EXPECT_GE(took, documented);
  EXPECT_GT(answered, 50) << "the bystander was answered while the guesses waited";
  EXPECT_LT(slowest, 250ms) << "a bystander QUERY waited for the attacker's backoff";
  EXPECT_EQ(stats_counter(bystander, 9000, "auth.failures"), std::uint64_t{kWrongTokens});
  EXPECT_EQ(stats_counter(bystander, 9001, "auth.delayed"), std::uint64_t{kWrongTokens - 3});
  EXPECT_EQ(stats_counter(bystander, 9002, "auth.tokens"), 3u);
}

TEST(DaemonRoles, TheDelayDoublesFromTheFirstPastTheFreeOnesUpToTheCap) {
  daemon::AccessSettings settings;  // the defaults: 3 free, 100 ms doubling to 10 s
  const auto delay = [&](int failure) {
    return daemon::AuthFailureThrottle::delay_of(settings, failure);
  };
  EXPECT_EQ(delay(1), 0ms);
  EXPECT_EQ(delay(3), 0ms);
  EXPECT_EQ(delay(4), 100ms);
  EXPECT_EQ(delay(5), 200ms);
  EXPECT_EQ(delay(10), 6400ms);
  EXPECT_EQ(delay(11), 10000ms);
  EXPECT_EQ(delay(1000000), 10000ms);
}

TEST(DaemonRoles, TokensCompareInFullOnly) {
  EXPECT_TRUE(daemon::tokens_equal("s3cret", "s3cret"));
  EXPECT_FALSE(daemon::tokens_equal("s3cret", "s3cre"));
  EXPECT_FALSE(daemon::tokens_equal("s3cret", "s3creT"));
  EXPECT_FALSE(daemon::tokens_equal("", "x"));
  EXPECT_TRUE(daemon::tokens_equal("", ""));
}

// ------------------------------------------------------------------------------ audit

TEST(DaemonRoles, EveryControlActionIsAuditedWithWhoAndTheResult) {
  CapturedLog log;
  {
    InProcessServer server(credential_lines());
    Client client(server.endpoint());
    client.handshake();
    client.send(2, protocol::Reload{""});
    client.expect_reply(2);
    client.send(3, protocol::Reload{kOperatorToken});
    client.expect_reply(3);
    client.send(4, protocol::RigControl{kRigTokenOfRoles, RigCommand::arm, 0.0});
    client.expect_reply(4);
    client.send(5, protocol::RigControl{"wrong", RigCommand::seek, 1.5});
    client.expect_reply(5);
    client.send(6, protocol::RigControl{"", RigCommand::estop, 0.0});
    client.expect_reply(6);
    protocol::RigPlayback playback;
    playback.token = kOperatorToken;
    playback.clip = "demo";
    client.send(7, playback);
    client.expect_reply(7);
    client.send(8, protocol::ListClips{});  // not a control action: no audit line
    client.expect_reply(8);
  }
  const std::vector<std::string> lines = log.lines_starting("audit: ");
  const std::vector<std::string> expected = {
      "audit: peer=127.0.0.1 credential=anonymous role=observer request=\"RELOAD\" "
      "result=refused: needs role operator",
      // The in-process server has no clip source to reload from: the audit line says so.
      "audit: peer=127.0.0.1 credential=desk role=operator request=\"RELOAD\" result=error: the "
      "command line: declares no [[clip]] and no --clip flag was given; a reload needs at least "
      "one clip",
      "audit: peer=127.0.0.1 credential=rigger role=rig request=\"RIG_CONTROL arm\" result=ok "
      "(state armed)",
      "audit: peer=127.0.0.1 credential=anonymous role=observer request=\"RIG_CONTROL seek 1.5\" "
      "result=refused: wrong token",
      "audit: peer=127.0.0.1 credential=anonymous role=observer request=\"RIG_CONTROL estop\" "
      "result=ok (state estopped)",
      "audit: peer=127.0.0.1 credential=desk role=operator request=\"RIG_PLAYBACK clip=\"demo\" "
      "mode=raw speed=1 loop=true\" result=refused: needs role rig",
  };
  EXPECT_EQ(lines, expected);
}

// ------------------------------------------------------------------------ client certificates

// Runs the openssl command in `folder`; a test failure when it fails.
bool openssl(const std::filesystem::path& folder, const std::string& arguments) {
  const std::string command =
      "cd '" + folder.string() + "' && openssl " + arguments + " >openssl.log 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_EQ(status, 0) << command;
  return status == 0;
}

// A CA, a server certificate for localhost, and client certificates made by openssl in a
// temporary folder (never committed keys).
struct TestPki {
  std::filesystem::path folder = make_temp_dir();
  bool made = make();
  ~TestPki() {
    std::error_code ignored;
    std::filesystem::remove_all(folder, ignored);
  }
  std::string path(const std::string& name) const { return (folder / name).string(); }
  bool issue(const std::string& name, const std::string& subject, const std::string& san) {
    std::ofstream(folder / (name + ".ext")) << "subjectAltName=" << san << "\n";
    return openssl(folder, "req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout " +
                               name + ".key -out " + name + ".csr -subj '/CN=" + subject + "'") &&
           openssl(folder, "x509 -req -in " + name +
                               ".csr -CA ca.pem -CAkey ca.key "
                               "-CAcreateserial -days 2 -out " +
                               name + ".pem -extfile " + name + ".ext");
  }
  bool make() {
    return openssl(folder,
                   "req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes "
                   "-keyout ca.key -out ca.pem -days 2 -subj '/CN=roles test CA'") &&
           issue("server", "localhost", "DNS:localhost,IP:127.0.0.1") &&
           issue("rigger", "rig-box", "DNS:rig-box.lab") &&
           issue("watcher", "watch-box", "email:watch@lab.example") &&
           issue("stranger", "nobody", "DNS:nobody.lab");
  }
};

// A blocking protocol client over TLS (net::TlsClient), presenting `certificate` (no
// certificate when empty).
class TlsProtocolClient {
 public:
  TlsProtocolClient(const std::string& endpoint, const TestPki& pki, const std::string& name)
      : socket_(endpoint.substr(endpoint.find("//") + 2)),
        tls_(socket_.fd(), daemon::parse_endpoint(endpoint),
             net::TlsClientOptions{.ca_file = pki.path("ca.pem"),
                                   .certificate_file = name.empty() ? "" : pki.path(name + ".pem"),
                                   .private_key_file = name.empty() ? "" : pki.path(name + ".key"),
                                   .server_name = "localhost"},
             std::chrono::steady_clock::now() + 5s) {}

  protocol::Message call(std::uint32_t request_id, protocol::Body body) {
    std::vector<std::byte> frame;
    protocol::encode(protocol::Message{request_id, std::move(body)}, frame);
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    tls_.write_all(frame, deadline);
    for (;;) {
      protocol::Message message;
      const protocol::ParseResult result = parser_.parse(pending_, message);
      pending_.erase(pending_.begin(),
                     pending_.begin() + static_cast<std::ptrdiff_t>(result.consumed));
      if (result.status == protocol::ParseStatus::complete) {
        if (message.request_id == request_id) return message;
        continue;
      }
      if (result.status == protocol::ParseStatus::bad)
        throw std::runtime_error("bad frame: " + result.reason);
      std::byte buffer[16384];
      std::size_t got = 0;
      const net::TlsClient::Status status = tls_.read_some(buffer, got);
      if (status == net::TlsClient::Status::done) {
        pending_.insert(pending_.end(), buffer, buffer + got);
      } else if (status == net::TlsClient::Status::closed ||
                 !net::wait_for_tls(socket_.fd(), status, deadline)) {
        throw std::runtime_error("no reply to request " + std::to_string(request_id));
      }
    }
  }

 private:
  Client socket_;  // the TCP connection only: its frames go through tls_
  net::TlsClient tls_;
  protocol::FrameParser parser_;
  std::vector<std::byte> pending_;
};

// Over TLS, a session's client certificate maps to its credential's role by subject CN or by a
// DNS or email subject alternative name; a certificate that maps to nothing, or none, leaves
// the anonymous role (none here). The audit line names the certificate's credential.
TEST(DaemonRoles, AClientCertificateGivesItsSessionTheRoleItMapsTo) {
  TestPki pki;
  ASSERT_TRUE(pki.made);
  const CapturedLog log;
  InProcessServer server(
      "anonymous_role = \"none\"\n"
      "[[server.credentials]]\nname = \"rig-box\"\nclient_cert = \"DNS:rig-box.lab\"\n"
      "role = \"rig\"\n"
      "[[server.credentials]]\nname = \"watch-box\"\nclient_cert = \"email:watch@lab.example\"\n"
      "role = \"observer\"\n"
      "[[server.credentials]]\nname = \"by-cn\"\nclient_cert = \"CN:watch-box\"\n"
      "role = \"operator\"\n"
      "[server.tls]\ncertificate = \"" +
          pki.path("server.pem") + "\"\nprivate_key = \"" + pki.path("server.key") +
          "\"\nclient_ca = \"" + pki.path("ca.pem") + "\"\n",
      "tls://127.0.0.1:0");
  const auto hello = [](TlsProtocolClient& client) {
    return std::holds_alternative<protocol::Welcome>(
        client.call(1, protocol::Hello{{protocol::kProtocolVersion}, "roles-test"}).body);
  };

  TlsProtocolClient rigger(server.endpoint(), pki, "rigger");
  ASSERT_TRUE(hello(rigger));
  const protocol::Message armed = rigger.call(2, protocol::RigControl{"", RigCommand::arm, 0.0});
  EXPECT_TRUE(std::holds_alternative<protocol::RigStatus>(armed.body)) << describe(armed);

  // CN:watch-box (operator) beats email:watch@lab.example (observer): the highest role wins.
  TlsProtocolClient watcher(server.endpoint(), pki, "watcher");
  ASSERT_TRUE(hello(watcher));
  EXPECT_FALSE(
      std::holds_alternative<protocol::Error>(watcher.call(2, protocol::ListClips{}).body));
  const protocol::Message disarm =
      watcher.call(3, protocol::RigControl{"", RigCommand::disarm, 0.0});
  ASSERT_TRUE(is_unauthorized(disarm)) << describe(disarm);
  EXPECT_EQ(std::get<protocol::Error>(disarm.body).text,
            "RIG_CONTROL disarm: needs role rig; this session is operator");

  for (const std::string name : {"stranger", ""}) {
    TlsProtocolClient anonymous(server.endpoint(), pki, name);
    ASSERT_TRUE(hello(anonymous));
    const protocol::Message list = anonymous.call(2, protocol::ListClips{});
    ASSERT_TRUE(is_unauthorized(list)) << name << ": " << describe(list);
    EXPECT_EQ(std::get<protocol::Error>(list.body).text,
              "LIST_CLIPS: needs role observer; this session is none");
  }
  const std::vector<std::string> audit = log.lines_starting("audit: ");
  ASSERT_EQ(audit.size(), 2u);
  EXPECT_EQ(audit[0],
            "audit: peer=127.0.0.1 credential=rig-box role=rig request=\"RIG_CONTROL arm\" "
            "result=ok (state armed)");
  EXPECT_EQ(audit[1],
            "audit: peer=127.0.0.1 credential=by-cn role=operator request=\"RIG_CONTROL disarm\" "
            "result=refused: needs role rig");
}

// ------------------------------------------------------------------------------ config

TEST(DaemonRolesConfig, CredentialErrorsAreLocatedAndNameTheKey) {
  using daemon::error_of;
  const std::string head = "[[server.credentials]]\nname = \"a\"\n";
  EXPECT_EQ(error_of(head + "token = \"t\"\nrole = \"admin\"\n"),
            "test.toml:4:8: server.credentials[0].role: must be one of none, observer, operator, "
            "rig; got \"admin\"");
  EXPECT_EQ(error_of(head + "token = \"\"\nrole = \"rig\"\n"),
            "test.toml:3:9: server.credentials[0].token: must not be empty (an empty token would "
            "match no request)");
  EXPECT_EQ(error_of(head + "token = \"t\"\n"),
            "test.toml:1:1: server.credentials[0]: role: missing (observer, operator or rig)");
  EXPECT_EQ(error_of(head + "role = \"rig\"\n"),
            "test.toml:1:1: server.credentials[0]: needs exactly one of token and client_cert");
  EXPECT_EQ(error_of(head + "token = \"t\"\nclient_cert = \"CN:x\"\nrole = \"rig\"\n"),
            "test.toml:1:1: server.credentials[0]: needs exactly one of token and client_cert");
  EXPECT_EQ(error_of(head + "client_cert = \"OU:x\"\nrole = \"rig\"\n"),
            "test.toml:3:15: server.credentials[0].client_cert: \"OU:x\": expected CN:NAME, "
            "DNS:NAME or email:ADDRESS");
  EXPECT_EQ(error_of(head + "token = \"t\"\nrole = \"none\"\n"),
            "test.toml:1:1: server.credentials[0]: role: none grants nothing; remove the "
            "credential");
  EXPECT_EQ(error_of("[[server.credentials]]\ntoken = \"t\"\nrole = \"rig\"\n"),
            "test.toml:1:1: server.credentials[0]: name: missing (every credential needs a name)");
  EXPECT_EQ(error_of(head + "token = \"t\"\nrole = \"rig\"\nsecret = 1\n"),
            "test.toml:5:10: server.credentials[0].secret: unknown key (expected name, token or "
            "client_cert, and role)");
  EXPECT_EQ(
      error_of(head + "token = \"t\"\nrole = \"rig\"\n" + head + "token = \"u\"\nrole = \"rig\"\n"),
      "test.toml:5:1: server.credentials[1].name \"a\": the same as the credential at "
      "test.toml:1:1");
  EXPECT_EQ(error_of(head + "token = \"t\"\nrole = \"rig\"\n[[server.credentials]]\nname = "
                            "\"b\"\ntoken = \"t\"\nrole = \"observer\"\n"),
            "test.toml:5:1: server.credentials[1].token: the same as the credential at "
            "test.toml:1:1");
  EXPECT_EQ(error_of("[server]\nanonymous_role = \"admin\"\n"),
            "test.toml:2:18: server.anonymous_role: must be one of auto, none, observer, "
            "operator, rig; got \"admin\"");
  EXPECT_EQ(error_of("[server]\nauth_backoff_ms = 0\n").substr(0, 33),
            "test.toml:2:19: server.auth_backo");
  EXPECT_EQ(error_of("[server]\ncredentials = \"x\"\n"),
            "test.toml:2:15: server.credentials: expected an array of tables "
            "([[server.credentials]] sections)");
}

TEST(DaemonRolesConfig, AnAuthTokenEqualToACredentialsTokenIsRefused) {
  daemon::ServerConfig config = daemon::parse_config(
      "[server]\nauth_token = \"same\"\n[[server.credentials]]\nname = \"a\"\ntoken = "
      "\"same\"\nrole = \"observer\"\n",
      "test.toml");
  daemon::ServerStats stats;
  try {
    daemon::AccessControl access(config, stats);
    ADD_FAILURE() << "no error";
  } catch (const daemon::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "test.toml:3:1: server.credentials: the token is the same as server.auth_token "
              "(which already grants role rig)");
  }
}

// The commented-out [[server.credentials]] examples of the reference config, uncommented: from
// the first "# [[server.credentials]]" line to the first line that is not a comment.
std::string reference_credentials() {
  std::istringstream in(daemon::reference_config_text());
  std::string block;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "# [[server.credentials]]") inside = true;
    if (!inside) continue;
    if (!line.starts_with("# ")) break;
    block += line.substr(2) + "\n";
  }
  EXPECT_TRUE(inside) << "no \"# [[server.credentials]]\" block in the reference config";
  return block;
}

TEST(DaemonRolesConfig, TheReferenceCredentialsBlockParses) {
  const daemon::ServerConfig config =
      daemon::parse_config(reference_credentials(), "reference.toml");
  ASSERT_EQ(config.access.credentials.size(), 2u);
  EXPECT_EQ(config.access.credentials[0].role, Role::operator_);
  EXPECT_EQ(config.access.credentials[1].client_cert, "CN:rig-laptop.lab.example");
  EXPECT_EQ(config.access.credentials[1].role, Role::rig);
}

TEST(DaemonRolesConfig, AnonymousRoleAutoFollowsWhetherAnythingAuthenticates) {
  daemon::ServerStats stats;
  const auto anonymous = [&](const std::string& text) {
    const daemon::ServerConfig config = daemon::parse_config(text, "test.toml");
    return daemon::AccessControl(config, stats).session_principal({}).role;
  };
  EXPECT_EQ(anonymous(""), Role::rig);
  EXPECT_EQ(anonymous("[server]\nauth_token = \"t\"\n"), Role::observer);
  EXPECT_EQ(anonymous("[server]\nanonymous_role = \"none\"\n"), Role::none);
  EXPECT_EQ(anonymous("[[server.credentials]]\nname = \"c\"\nclient_cert = \"CN:c\"\nrole = "
                      "\"rig\"\n"),
            Role::observer);
}

TEST(DaemonRolesConfig, ACertificateGetsTheHighestRoleOfItsIdentities) {
  const daemon::ServerConfig config = daemon::parse_config(
      "[server]\nanonymous_role = \"none\"\n"
      "[[server.credentials]]\nname = \"by-cn\"\nclient_cert = \"CN:box\"\nrole = \"observer\"\n"
      "[[server.credentials]]\nname = \"by-dns\"\nclient_cert = \"DNS:box.lab\"\nrole = "
      "\"rig\"\n",
      "test.toml");
  daemon::ServerStats stats;
  const daemon::AccessControl access(config, stats);
  EXPECT_EQ(access.session_principal({"CN:box"}).credential, "by-cn");
  const daemon::Principal both = access.session_principal({"CN:box", "DNS:box.lab"});
  EXPECT_EQ(both.credential, "by-dns");
  EXPECT_EQ(both.role, Role::rig);
  EXPECT_EQ(access.session_principal({"CN:other"}).credential, "anonymous");
  EXPECT_EQ(access.session_principal({"CN:other"}).role, Role::none);
}

}  // namespace
}  // namespace mocap::test
