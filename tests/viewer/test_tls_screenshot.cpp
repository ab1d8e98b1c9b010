// mocap-view over TLS (--ca, docs/viewer.md): mocapd on a tls:// listener whose certificate a
// test CA (made here by the openssl command, never committed) signed. With that CA the viewer
// takes its screenshot; with another CA it fails, naming the endpoint and the reason; a TLS
// flag for a plain server is refused naming the flag.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "viewer_test_support.hpp"

namespace mocap::viewer {
namespace {

using namespace mocap::viewer::testing;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class TlsScreenshot : public ::testing::Test {
 protected:
  void SetUp() override {
#if !defined(MOCAP_MOCAPD_PATH) || !defined(MOCAP_VIEW_PATH)
    GTEST_SKIP() << "mocapd or mocap-view is not part of this build";
#else
    if (!have_program("xvfb-run") || !have_program("Xvfb"))
      GTEST_SKIP() << "xvfb-run/Xvfb not installed (apt-get install xvfb xauth)";
    if (!have_program("openssl")) GTEST_SKIP() << "the openssl command is not installed";
    dir_ = fs::temp_directory_path() /
           ("mocap-view-tls-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    make_certificates();
    start_server();
#endif
  }

  void TearDown() override {
    server_.reset();  // stopped before its directory goes
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  void openssl(const std::string& arguments) {
    const std::string command =
        "cd '" + dir_.string() + "' && openssl " + arguments + " >>openssl.log 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command << "\n"
                                               << read_text(dir_ / "openssl.log");
  }

  // Two CAs; the server's certificate (localhost, 127.0.0.1) from the first.
  void make_certificates() {
    const std::string ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    for (const std::string ca : {"ca", "other-ca"})
      openssl("req -x509 " + ec + " -keyout " + ca + ".key -out " + ca +
              ".pem -days 2 -subj '/CN=" + ca + "'");
    openssl("req " + ec + " -keyout server.key -out server.csr -subj '/CN=localhost'");
    std::ofstream(dir_ / "server.ext") << "subjectAltName=DNS:localhost,IP:127.0.0.1\n";
    openssl(
        "x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem "
        "-days 2 -extfile server.ext");
  }

  // Listening on tls:// and plain endpoints, configured by a file (TLS has no command-line
  // flags).
  void start_server() {
#ifdef MOCAP_MOCAPD_PATH
    const fs::path config = dir_ / "mocapd.toml";
    std::ofstream(config) << "[server]\nlisten = [\"tls://127.0.0.1:0\", \"127.0.0.1:0\"]\n"
                          << "[server.tls]\ncertificate = \"server.pem\"\n"
                          << "private_key = \"server.key\"\n[log]\nlevel = \"warn\"\n";
    server_.emplace(MOCAP_MOCAPD_PATH, dir_, config, 2);
    for (const std::string& endpoint : server_->endpoints())
      (endpoint.starts_with("tls://") ? tls_endpoint_ : plain_endpoint_) = endpoint;
    ASSERT_FALSE(tls_endpoint_.empty()) << "mocapd listed no tls:// endpoint";
    ASSERT_FALSE(plain_endpoint_.empty()) << "mocapd listed no plain endpoint";
#endif
  }

  // Runs mocap-view --screenshot with `flags`; its exit status, its stderr in `errors`.
  int screenshot(const std::string& server, const std::string& flags, const fs::path& png,
                 std::string& errors) {
    std::ostringstream command;
#ifdef MOCAP_VIEW_PATH
    command << kViewerEnvironment << "xvfb-run -a -s '-screen 0 640x480x24' " << MOCAP_VIEW_PATH
            << " --server " << server << " " << flags << " --time 0.5 --size 320x240"
            << " --screenshot " << png << " 2>" << (dir_ / "stderr.txt");
#endif
    const int status = std::system(command.str().c_str());
    errors = read_text(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  }

  fs::path dir_;
  std::optional<MocapdChild> server_;
  std::string tls_endpoint_;
  std::string plain_endpoint_;
};

TEST_F(TlsScreenshot, TheServersCaLetsTheViewerDrawTheCharacter) {
  const fs::path png = dir_ / "tls.png";
  std::string errors;
  ASSERT_EQ(screenshot(tls_endpoint_, "--ca " + (dir_ / "ca.pem").string(), png, errors), 0)
      << errors;
  const Image image = read_png(png);
  ASSERT_EQ(image.width, 320);
  ASSERT_EQ(image.height, 240);
  int character = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) character += is_character(image.at(x, y));
  EXPECT_GT(character, 100) << "the poses did not arrive over TLS";
}

TEST_F(TlsScreenshot, AnotherCaIsRefusedNamingTheEndpoint) {
  const fs::path png = dir_ / "refused.png";
  std::string errors;
  EXPECT_EQ(screenshot(tls_endpoint_, "--ca " + (dir_ / "other-ca.pem").string(), png, errors), 1)
      << errors;
  EXPECT_NE(errors.find("mocap-view: server " + tls_endpoint_ + ": "), std::string::npos) << errors;
  EXPECT_NE(errors.find("certificate verify failed"), std::string::npos) << errors;
  EXPECT_FALSE(fs::exists(png));
}

TEST_F(TlsScreenshot, ATlsFlagForAPlainServerIsRefused) {
  std::string errors;
  EXPECT_EQ(
      screenshot(plain_endpoint_, "--ca " + (dir_ / "ca.pem").string(), dir_ / "plain.png", errors),
      1);
  EXPECT_NE(errors.find("--ca is for TLS: use --server tls://HOST:PORT, not " + plain_endpoint_),
            std::string::npos)
      << errors;
}

}  // namespace
}  // namespace mocap::viewer
