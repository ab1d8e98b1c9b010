// The client library over TLS (ClientOptions::tls, mocap/net/tls_client.hpp) against the real
// mocapd on a tls:// listener, with a CA and certificates made here by the openssl command.
// tests/server/test_tls.py checks the refusals on both sides and the Python client. The
// ClientTlsSession tests drive net::TlsClient itself against an in-process OpenSSL server on a
// socketpair, for what a server cannot be made to do on cue (close at once, read close_notify).

#include <arpa/inet.h>
#include <netinet/in.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "mocap/client/client.hpp"
#include "mocap/net/owned_fd.hpp"
#include "mocap/net/tls_client.hpp"

namespace mocap::client {
namespace {

#ifdef MOCAP_MOCAPD_PATH
constexpr const char* kMocapdPath = MOCAP_MOCAPD_PATH;
#else
constexpr const char* kMocapdPath = nullptr;
#endif

// `openssl ARGS...` in `dir`; what went wrong when it did not succeed, else "".
std::string openssl(const std::filesystem::path& dir, std::vector<std::string> args) {
  // Every key is a P-256 one, made without a passphrase.
  if (args.front() == "req")
    args.insert(args.begin() + 1,
                {"-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"});
  std::vector<std::string> argv{"/bin/sh", "-c", "cd \"$0\" && exec openssl \"$@\"", dir.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  const test::CommandResult result = test::run_command(argv);
  if (result.exit_code == 0) return "";
  return "openssl " + args.front() + " exited with " + std::to_string(result.exit_code) + ": " +
         result.err;
}

class ClientTls : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!kMocapdPath) return;
    dir_ = test::make_temp_dir("mocap-client-tls-");
    std::ofstream(dir_ / "san.ext") << "subjectAltName=DNS:localhost,IP:127.0.0.1\n";
    std::ofstream(dir_ / "client.ext") << "basicConstraints=CA:FALSE\n";
    const std::vector<std::vector<std::string>> steps{
        {"req", "-x509", "-keyout", "ca.key", "-out", "ca.pem", "-days", "2", "-subj",
         "/CN=client test CA"},
        {"req", "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost"},
        {"x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
         "-CAcreateserial", "-out", "server.pem", "-days", "2", "-extfile", "san.ext"},
        {"req", "-keyout", "client.key", "-out", "client.csr", "-subj", "/CN=client"},
        {"x509", "-req", "-in", "client.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
         "-CAcreateserial", "-out", "client.pem", "-days", "2", "-extfile", "client.ext"}};
    for (const auto& step : steps) {
      setup_error_ = openssl(dir_, step);
      if (!setup_error_.empty()) return;
    }
    std::ofstream(dir_ / "mocapd.toml") << "[server.tls]\n"
                                        << "certificate = \"server.pem\"\n"
                                        << "private_key = \"server.key\"\n"
                                        << "client_ca = \"ca.pem\"\n"
                                        << "require_client_cert = true\n"
                                        << "min_version = \"1.3\"\n";
    try {
      daemon_ = std::make_unique<test::Daemon>(
          kMocapdPath, std::vector<std::string>{"--config", (dir_ / "mocapd.toml").string(),
                                                "--listen", "tls://127.0.0.1:0"});
    } catch (const std::exception& e) {
      setup_error_ = e.what();
    }
  }
  static void TearDownTestSuite() {
    daemon_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  void SetUp() override {
    if (!kMocapdPath) GTEST_SKIP() << "mocapd was not built (no TARGET mocapd at configure time)";
    // In SetUp, not SetUpTestSuite: a failure there would only mark every test skipped.
    ASSERT_TRUE(daemon_) << "no TLS mocapd: " << setup_error_;
  }

  // The tls:// endpoint (the plain 127.0.0.1 one test::Daemon adds comes first).
  static Endpoint tls_endpoint() { return parse_endpoint(daemon_->endpoints().at(1)); }
  static ClientOptions good_options() {
    ClientOptions options;
    options.timeout = std::chrono::milliseconds(3000);
    options.tls = {.ca_file = (dir_ / "ca.pem").string(),
                   .certificate_file = (dir_ / "client.pem").string(),
                   .private_key_file = (dir_ / "client.key").string(),
                   .server_name = ""};
    return options;
  }
  // The ConnectionError text of connecting (and asking once) with `options`, "" if served.
  static std::string refusal(const Endpoint& endpoint, const ClientOptions& options) {
    try {
      Client client(endpoint, options);
      client.list_clips();
    } catch (const ConnectionError& error) {
      return error.what();
    }
    return "";
  }

  static inline std::filesystem::path dir_;
  static inline std::unique_ptr<test::Daemon> daemon_;
  static inline std::string setup_error_;
};

TEST_F(ClientTls, RequestsAndStreamsGoThroughTls) {
  const Endpoint endpoint = tls_endpoint();
  EXPECT_TRUE(endpoint.tls);
  Client client(endpoint, good_options());
  EXPECT_EQ(client.list_clips().at(0).name, "demo");
  EXPECT_EQ(client.get_skeleton("demo").bones.size(), 31u);
  // POSE frames leave the server through the session's TLS writes, not the stream thread's
  // direct sends: a stream at 200 Hz must arrive in order, every frame sent or counted dropped.
  protocol::Subscribe request;
  request.clip = "demo";
  request.rate_hz = 200.0;
  std::vector<std::uint64_t> sequence;
  std::vector<std::uint32_t> dropped;
  client.subscribe(request, [&](const protocol::Pose& pose) {
    sequence.push_back(pose.sequence);
    dropped.push_back(pose.dropped_frames);
  });
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (std::chrono::steady_clock::now() < until) client.poll(std::chrono::milliseconds(50));
  ASSERT_GE(sequence.size(), 50u);
  for (std::size_t i = 1; i < sequence.size(); ++i)
    EXPECT_EQ(sequence[i], sequence[i - 1] + 1 + dropped[i]) << "frame " << i;
  // Pipelined requests in one TLS write come back by id.
  const auto ids =
      client.send_batch({protocol::ListClips{}, protocol::StatsRequest{}, protocol::ListClips{}});
  for (const std::uint32_t id : ids) EXPECT_EQ(client.wait(id).request_id, id);
}

TEST_F(ClientTls, CertificateChecksFailWithWhatFailed) {
  const Endpoint endpoint = tls_endpoint();
  ClientOptions wrong_name = good_options();
  wrong_name.tls.server_name = "mocap.example";
  const std::string name_error = refusal(endpoint, wrong_name);
  EXPECT_NE(name_error.find("TLS handshake with " + endpoint.to_string() + " failed"),
            std::string::npos)
      << name_error;
  EXPECT_NE(name_error.find("hostname mismatch (the certificate is not for mocap.example)"),
            std::string::npos)
      << name_error;

  ClientOptions system_cas = good_options();
  system_cas.tls.ca_file.clear();  // the system's CAs do not know the test CA
  const std::string untrusted = refusal(endpoint, system_cas);
  // mocapd sends its CA along (OpenSSL builds the chain from client_ca): a root not trusted.
  EXPECT_TRUE(
      untrusted.find("certificate verify failed: unable to get local issuer certificate") !=
          std::string::npos ||
      untrusted.find("certificate verify failed: self-signed certificate in certificate chain") !=
          std::string::npos)
      << untrusted;

  ClientOptions no_certificate = good_options();
  no_certificate.tls.certificate_file.clear();
  no_certificate.tls.private_key_file.clear();
  const std::string required = refusal(endpoint, no_certificate);
  EXPECT_NE(required.find("certificate required (the server refused this client's TLS session)"),
            std::string::npos)
      << required;

  ClientOptions missing_ca = good_options();
  missing_ca.tls.ca_file = (dir_ / "absent.pem").string();
  EXPECT_NE(refusal(endpoint, missing_ca).find("CA file " + missing_ca.tls.ca_file),
            std::string::npos);

  // A plain connection to the TLS port is no session either.
  Endpoint plain = endpoint;
  plain.tls = false;
  EXPECT_NE(refusal(plain, good_options()).find("server closed the connection"), std::string::npos);
}

TEST_F(ClientTls, PlainEndpointsIgnoreTheTlsOptions) {
  Client plain(parse_endpoint(daemon_->endpoints().at(0)), good_options());
  EXPECT_EQ(plain.list_clips().at(0).name, "demo");
}

// The server's side of one TLS session over `fd` (blocking), with the test CA's server
// certificate from `dir` and TLS `max_version` at the most (0: the newest): the handshake,
// then `after_handshake`, then `fd` is closed without close_notify. False when the handshake
// failed.
bool serve_tls_session(net::OwnedFd fd, const std::filesystem::path& dir,
                       const std::function<void(SSL*)>& after_handshake, int max_version = 0) {
  const std::unique_ptr<SSL_CTX, decltype(&::SSL_CTX_free)> context(
      ::SSL_CTX_new(::TLS_server_method()), &::SSL_CTX_free);
  if (!context || ::SSL_CTX_set_max_proto_version(context.get(), max_version) != 1 ||
      ::SSL_CTX_use_certificate_chain_file(context.get(), (dir / "server.pem").c_str()) != 1 ||
      ::SSL_CTX_use_PrivateKey_file(context.get(), (dir / "server.key").c_str(),
                                    SSL_FILETYPE_PEM) != 1)
    return false;
  const std::unique_ptr<SSL, decltype(&::SSL_free)> session(::SSL_new(context.get()), &::SSL_free);
  if (!session || ::SSL_set_fd(session.get(), fd.get()) != 1 || ::SSL_accept(session.get()) != 1)
    return false;
  after_handshake(session.get());
  return true;
}

// A socketpair: the client's end here, the other served by serve_tls_session in a thread, which
// is joined (after the client's end is closed, so that it cannot wait for ever) when this goes.
class TlsPeer {
 public:
  TlsPeer(const std::filesystem::path& dir, std::function<void(SSL*)> after_handshake) {
    int ends[2] = {-1, -1};
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0)
      throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
    client_.reset(ends[0]);
    server_ = std::thread([this, server_end = ends[1], dir, after = std::move(after_handshake)] {
      served_ = serve_tls_session(net::OwnedFd(server_end), dir, after);
    });
  }
  TlsPeer(const TlsPeer&) = delete;
  TlsPeer& operator=(const TlsPeer&) = delete;
  ~TlsPeer() {
    client_.reset();
    if (server_.joinable()) server_.join();
  }

  int client_fd() const noexcept { return client_.get(); }
  // Waits for the server's side to end; true when its handshake succeeded.
  bool finished() {
    server_.join();
    return served_;
  }

 private:
  net::OwnedFd client_;
  std::thread server_;
  bool served_ = false;
};

using ClientTlsSession = ClientTls;

TEST_F(ClientTlsSession, WritingToAServerThatClosedIsAnErrorNotSigpipe) {
  // SIGPIPE's default action ends the process: a write that raised it would kill the test.
  std::signal(SIGPIPE, SIG_DFL);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  TlsPeer peer(dir_, [](SSL*) {});  // the server closes right after the handshake
  net::TlsClient tls(peer.client_fd(), parse_endpoint("tls://localhost:47800"), good_options().tls,
                     deadline);
  ASSERT_TRUE(peer.finished());
  const std::vector<std::byte> request(64, std::byte{0x4d});
  try {
    tls.write_all(request, deadline);
    ADD_FAILURE() << "a write to a closed server succeeded";
  } catch (const net::TlsError& error) {
    EXPECT_NE(std::string(error.what()).find("TLS write to tls://localhost:47800"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(ClientTlsSession, ShutdownSendsCloseNotify) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  int server_read_error = 0;
  TlsPeer peer(dir_, [&](SSL* session) {
    char byte = 0;
    server_read_error = ::SSL_get_error(session, ::SSL_read(session, &byte, 1));
  });
  net::TlsClient tls(peer.client_fd(), parse_endpoint("tls://localhost:47800"), good_options().tls,
                     deadline);
  EXPECT_EQ(tls.shutdown(), net::TlsClient::Status::done);
  ASSERT_TRUE(peer.finished());
  // close_notify, not the bare end of the stream (SSL_ERROR_SYSCALL or SSL_ERROR_SSL).
  EXPECT_EQ(server_read_error, SSL_ERROR_ZERO_RETURN);
}

// `mocapctl bench --redis` against a TLS 1.2 server that asks for a renegotiation (HelloRequest)
// with its reply to the first GET of the run and then never answers again. The next batch's
// write waits for the server's part of the new handshake (SSL_write wants a read) while the
// socket stays writable: the epoll loop must wait for input, time out and say so, not wake for
// output over and over (a busy loop that never ends, as the socket is always writable).
TEST_F(ClientTlsSession, BenchWaitsForInputWhenATlsWriteNeedsARead) {
  const net::OwnedFd listener(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  ASSERT_EQ(::bind(listener.get(), reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(listener.get(), 1), 0);
  ASSERT_EQ(::getsockname(listener.get(), reinterpret_cast<sockaddr*>(&address), &length), 0);
  const std::string endpoint = "tls://127.0.0.1:" + std::to_string(ntohs(address.sin_port));

  bool renegotiation_asked = false;
  std::thread server([&] {
    pollfd incoming{listener.get(), POLLIN, 0};
    if (::poll(&incoming, 1, 10'000) != 1) return;
    serve_tls_session(
        net::OwnedFd(::accept4(listener.get(), nullptr, nullptr, SOCK_CLOEXEC)), dir_,
        [&](SSL* session) {
          const std::string get = "*2\r\n$3\r\nGET\r\n$11\r\nmocap-bench\r\n";
          const std::string reply = "$1\r\nv\r\n";
          // The GET that checks the key, then the first of the timed run.
          for (int request = 0; request < 2; ++request) {
            std::string got(get.size(), '\0');
            for (std::size_t have = 0; have < got.size();) {
              const int n =
                  ::SSL_read(session, got.data() + have, static_cast<int>(got.size() - have));
              if (n <= 0) return;
              have += static_cast<std::size_t>(n);
            }
            if (request == 1) {
              if (::SSL_renegotiate(session) != 1 || ::SSL_do_handshake(session) != 1) return;
              renegotiation_asked = true;
            }
            if (::SSL_write(session, reply.data(), static_cast<int>(reply.size())) <= 0) return;
          }
          // The client's ClientHello stays unread until it hangs up.
          pollfd hang_up{::SSL_get_fd(session), POLLRDHUP, 0};
          ::poll(&hang_up, 1, 15'000);
        },
        TLS1_2_VERSION);
  });
  // `timeout` ends a bench that spins (exit 124) instead of failing the ctest run by its time.
  const test::CommandResult bench = test::run_command(
      {"/usr/bin/timeout", "10", MOCAP_MOCAPCTL_PATH, "--ca", (dir_ / "ca.pem").string(),
       "--server-name", "localhost", "--timeout-ms", "1000", "bench", "--redis", endpoint,
       "--connections", "1", "--pipeline", "1", "--seconds", "5"});
  server.join();
  EXPECT_TRUE(renegotiation_asked);
  EXPECT_EQ(bench.exit_code, 1) << bench.err;
  EXPECT_NE(bench.err.find("no reply within 1000 ms"), std::string::npos) << bench.err;
}

}  // namespace
}  // namespace mocap::client
