// The client library over TLS (ClientOptions::tls, mocap/net/tls_client.hpp) against the real
// mocapd on a tls:// listener, with a CA and certificates made here by the openssl command.
// tests/server/test_tls.py checks the refusals on both sides and the Python client.

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "mocap/client/client.hpp"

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

}  // namespace
}  // namespace mocap::client
