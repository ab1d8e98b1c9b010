// libFuzzer target for mocapd's sessions. A real mocap::daemon::Server (the embedded demo clip,
// its io_context on a background thread) is started once, listening on a Unix socket in a
// temporary folder and on tls://127.0.0.1:0 with an EC P-256 key and a self-signed certificate
// made there at start-up. Every input opens a connection (the Unix socket, or TLS over TCP with
// the server's certificate checked against the one made), sends HELLO and then the frames the
// input describes, reads every reply until the server closes the connection, and finally checks
// on a fresh connection of the same kind that the server still answers HELLO + TIME. Reported as
// a crash: an exception leaving the server's io_context (mocapd would exit), a server that no
// longer answers, a failed TLS handshake, a frame from the server that does not decode or that
// only clients may send, and any sanitizer report.
//
// Input format, read front to back (reads past the end give zeros, so every input is valid):
//   options u8   bit 0: no automatic HELLO first (the requests then meet the handshake checks)
//                bit 1: connect to the tls:// listener; the same bytes then go in TLS records
//                (the end of the request is the client's close_notify instead of a half-close)
//   then up to kMaxOperations operations: `op u8` (taken modulo the count) and its fields:
//    0 HELLO         id, u8 version_count (% 70), that many u8 versions, str client_name
//    1 LIST_CLIPS    id
//    2 GET_SKELETON  id, str clip
//    3 QUERY         id, str clip, u8 mode, u8 kind, u8 flags, bones, times
//    4 SUBSCRIBE     id, str clip, u8 mode, u8 kind, u8 flags, f64 rate, f64 start, f64 speed,
//                    bones
//    5 UNSUBSCRIBE   id, u8 subscription_id
//    6 TIME          id, u64 client_send_ns
//    7 STATS         id
//    8 RELOAD        id, str token
//    9 RIG_CONTROL   id, str token, u8 command, f64 seek_time
//   10 RIG_PLAYBACK  id, str token, str clip, u8 mode, f64 speed, u8 loop
//   11 ERROR         id, u8 code, u8 failed_type, str text (clients may send ERROR too)
//   12 server type   id, u8 type (% 12: WELCOME, CLIPS, ...), u8 n, n payload bytes
//   13 any frame     id, u16 type, u8 flags, u16 n, n payload bytes, u8 lie, and when lie is
//                    odd a u32 payload_size that replaces the real one in the header
//   14 raw bytes     u8 n, n bytes (break the framing, split frames)
// where id = u8 request id; enum and flag bytes go on the wire as given (out of range ones are
// malformed); bones = u8 count, then u8 bone indices; times = u8 n (% 17) f64 values, then
// u16 time_count (% 4097), the values repeated to that many (0 when n = 0);
// f64 = u8 selector: below 0x80 one of kDoubles, else u64 raw bits (NaN and inf included);
// str = u8 selector % 6:
//   0  the field's usual value: clip "demo", a (wrong) token, a client name, a text
//   1  u8 n, then n raw bytes (any bytes: invalid UTF-8 included)
//   2  huge: u8 n (% 16) prefix bytes, u8 m (% 8 + 1) pattern bytes, u16 length: the prefix,
//      then the pattern repeated, cut to exactly `length` bytes (invalid UTF-8 when it cuts
//      a sequence)
//   3  empty
//   4  the usual value followed by u8 n (% 16) raw bytes (names that almost match)
//   5  huge valid UTF-8: u8 n (% 16) prefix bytes, a code point (u8 selector: below 0x80 one
//      of kCodePoints, else u32 % 0x110000), u16 length: the prefix, then the code point
//      repeated while it fits in `length` bytes (e.g. "x" + "é" x 32000)
// Strings are written byte for byte (protocol/SPEC.md section 3 `str`), not through the
// encoder, which refuses invalid UTF-8; the server must answer those with malformed_payload.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <variant>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <asio/io_context.hpp>
#include <asio/post.hpp>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include "clip_store.hpp"
#include "mocap/net/connect.hpp"
#include "mocap/net/endpoint.hpp"
#include "mocap/net/owned_fd.hpp"
#include "mocap/net/tls_client.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"
#include "mocap/protocol/wire.hpp"
#include "server.hpp"

namespace {

using namespace mocap::protocol;
using Clock = std::chrono::steady_clock;

// RELOAD needs this token, which no input can produce: libFuzzer learns at most the first 64
// bytes of a compared string. A successful RELOAD rebuilds the demo clip on the worker pool
// (about 0.7 s under ASan); inputs repeating it would pile rebuilds up and slow the run to a few
// inputs per second. tests/server cover reloading; here every RELOAD is refused.
constexpr std::string_view kAuthToken =
    "3f9c1a7e52d04b8e9a6f0c2d7b1e4a5938c6f2d0e7a1b4c9d2f5e8a0b3c6d9f1e4a7b0c3";  // 72 bytes
// A plausible token to send: same start, but short.
constexpr std::string_view kWrongToken = "3f9c1a7e52d04b8e";
constexpr std::size_t kMaxOperations = 64;
constexpr std::size_t kMaxQueryTimes = 4096;
// Sessions ended by a fatal framing error linger (session.hpp kLingerAfterFatal) before they
// close. Inputs wait while this many are open, so lingering sessions never fill the
// connection limit below and make the liveness check fail for a reason that is no bug.
constexpr std::uint64_t kMaxOpenSessions = 128;
constexpr std::uint32_t kMaxConnections = 512;
// Bounds per input, together under libFuzzer's -timeout=10: the wait for lingering sessions; a
// session that has not closed this long after the client's EOF is abandoned (closed from our
// side); the wait for the worker pool; the liveness check must answer within its own bound.
constexpr auto kLingerWaitTimeout = std::chrono::seconds(2);
constexpr auto kExchangeTimeout = std::chrono::seconds(2);
constexpr auto kWorkerWaitTimeout = std::chrono::seconds(2);
constexpr auto kLivenessTimeout = std::chrono::seconds(3);
constexpr std::uint32_t kWorkerThreads = 2;

constexpr std::array<double, 16> kDoubles = {0.0,
                                             0.5,
                                             1.0,
                                             2.0,
                                             -0.5,
                                             -1.0,
                                             1e-300,
                                             1e300,
                                             60.0,
                                             120.0,
                                             2000.0,
                                             1e9,
                                             -0.0,
                                             std::numeric_limits<double>::infinity(),
                                             -std::numeric_limits<double>::infinity(),
                                             std::numeric_limits<double>::quiet_NaN()};

// One of each UTF-8 length, and the ends of the ranges.
constexpr std::array<char32_t, 8> kCodePoints = {0xE9,   0x80,   0x7FF,   0x800,
                                                 0x20AC, 0xFFFD, 0x1F600, 0x10FFFF};

constexpr std::array<MessageType, 12> kServerTypes = {
    MessageType::welcome,     MessageType::error,        MessageType::clips,
    MessageType::skeleton,    MessageType::poses,        MessageType::subscribed,
    MessageType::pose,        MessageType::unsubscribed, MessageType::time_reply,
    MessageType::stats_reply, MessageType::reloaded,     MessageType::rig_status};

// The options byte of an input.
constexpr std::uint8_t kOptionNoHello = 1 << 0;
constexpr std::uint8_t kOptionTls = 1 << 1;

// The address of the tls:// listener, and the name its certificate is made for.
constexpr const char* kLoopbackAddress = "127.0.0.1";

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_session: %s\n", what.c_str());
  std::abort();
}

// ------------------------------------------------------------------------------ the certificate

template <auto Free>
struct OpenSslDeleter {
  template <typename T>
  void operator()(T* object) const noexcept {
    Free(object);
  }
};
using PrivateKey = std::unique_ptr<EVP_PKEY, OpenSslDeleter<&::EVP_PKEY_free>>;
using Certificate = std::unique_ptr<X509, OpenSslDeleter<&::X509_free>>;
using CertificateExtension =
    std::unique_ptr<X509_EXTENSION, OpenSslDeleter<&::X509_EXTENSION_free>>;
using PemFile = std::unique_ptr<BIO, OpenSslDeleter<&::BIO_free_all>>;

// Every reason OpenSSL queued since the last call, oldest first.
std::string openssl_reasons() {
  std::string text;
  while (const unsigned long code = ::ERR_get_error()) {
    const char* reason = ::ERR_reason_error_string(code);
    if (!text.empty()) text += "; ";
    text += reason != nullptr ? reason : "OpenSSL error " + std::to_string(code);
  }
  return text.empty() ? "no reason given" : text;
}

struct TlsFiles {
  std::filesystem::path certificate;
  std::filesystem::path private_key;
};

template <typename Write>
void write_pem(const std::filesystem::path& path, const char* what, Write write) {
  const PemFile file(::BIO_new_file(path.c_str(), "w"));
  if (!file || write(file.get()) != 1)
    fail("cannot write the " + std::string(what) + " " + path.string() + ": " + openssl_reasons());
}

// A fresh EC P-256 key and a certificate for kLoopbackAddress signed with it, written to `dir`
// as PEM: the server presents it, and the harness trusts exactly it.
TlsFiles make_self_signed_certificate(const std::filesystem::path& dir) {
  const PrivateKey key(EVP_EC_gen("P-256"));
  const Certificate certificate(::X509_new());
  if (!key || !certificate) fail("cannot make a key and certificate: " + openssl_reasons());
  X509* cert = certificate.get();
  ::X509_set_version(cert, X509_VERSION_3);
  ::ASN1_INTEGER_set(::X509_get_serialNumber(cert), 1);
  // Valid from an hour ago (clock steps) for longer than any fuzzing run.
  ::X509_gmtime_adj(::X509_getm_notBefore(cert), -3600L);
  ::X509_gmtime_adj(::X509_getm_notAfter(cert), 365L * 24 * 3600);
  X509_NAME* name = ::X509_get_subject_name(cert);
  ::X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                               reinterpret_cast<const unsigned char*>("mocap-fuzz-session"), -1, -1,
                               0);
  ::X509_set_issuer_name(cert, name);
  ::X509_set_pubkey(cert, key.get());
  X509V3_CTX extension_context;
  X509V3_set_ctx_nodb(&extension_context);
  ::X509V3_set_ctx(&extension_context, cert, cert, nullptr, nullptr, 0);
  const std::string alt_name = std::string("IP:") + kLoopbackAddress;
  const CertificateExtension address(
      ::X509V3_EXT_conf_nid(nullptr, &extension_context, NID_subject_alt_name, alt_name.c_str()));
  if (!address || ::X509_add_ext(cert, address.get(), -1) != 1 ||
      ::X509_sign(cert, key.get(), ::EVP_sha256()) == 0)
    fail("cannot sign the certificate: " + openssl_reasons());

  const TlsFiles files{dir / "certificate.pem", dir / "private_key.pem"};
  write_pem(files.private_key, "private key", [&](BIO* file) {
    return ::PEM_write_bio_PrivateKey(file, key.get(), nullptr, nullptr, 0, nullptr, nullptr);
  });
  // mocapd refuses a key other users can read (in a folder only we can enter, as mkdtemp made).
  std::error_code ec;
  std::filesystem::permissions(
      files.private_key, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write,
      ec);
  if (ec) fail("cannot make " + files.private_key.string() + " private: " + ec.message());
  write_pem(files.certificate, "certificate",
            [&](BIO* file) { return ::PEM_write_bio_X509(file, cert); });
  return files;
}

// ------------------------------------------------------------------------------ the server

struct ServedDaemon {
  std::filesystem::path dir;
  std::string socket_path;
  std::uint16_t tls_port = 0;               // of the tls:// listener
  mocap::net::TlsClientOptions tls_client;  // trusts only the certificate made at start-up
  asio::io_context io{1};
  std::unique_ptr<mocap::daemon::Server> server;
  std::thread io_thread;
};

// Never freed: it serves until the process exits. Its threads allocate between inputs, so
// libFuzzer soon stops its per-input leak check; LeakSanitizer still checks at exit.
ServedDaemon* g_daemon = nullptr;
bool g_trace_replies = false;  // MOCAP_FUZZ_SESSION_LOG set: print every reply too

void run_io(ServedDaemon* daemon) {
  try {
    daemon->io.run();
  } catch (const std::exception& e) {
    fail(std::string("an exception left the server's io_context (mocapd would exit): ") + e.what());
  } catch (...) {
    fail("a non-std exception left the server's io_context (mocapd would exit)");
  }
  fail("the server's io_context returned: it stopped serving");
}

// The Server's asio::signal_set takes over SIGINT/SIGTERM/SIGHUP; libFuzzer needs its own
// SIGINT/SIGTERM handling (it stops and reports on them), and a fuzzer never reloads by signal.
class SavedSignalHandlers {
 public:
  SavedSignalHandlers() {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], nullptr, &saved_[i]);
  }
  void restore() const {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &saved_[i], nullptr);
  }

 private:
  static constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};
  std::array<struct sigaction, kSignals.size()> saved_{};
};

// Every log statement is formatted (so hostile strings go through the log calls too) but goes
// nowhere, unless MOCAP_FUZZ_SESSION_LOG names a level: then the log and a line per reply go to
// stderr (to see what a crashing input does).
void install_logger() {
  const char* level = std::getenv("MOCAP_FUZZ_SESSION_LOG");
  g_trace_replies = level != nullptr;
  spdlog::sink_ptr sink;
  if (level)
    sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  else
    sink = std::make_shared<spdlog::sinks::null_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("mocapd", std::move(sink));
  logger->set_level(level ? spdlog::level::from_str(level) : spdlog::level::trace);
  spdlog::set_default_logger(std::move(logger));
}

mocap::daemon::ServerOptions server_options(const ServedDaemon& daemon, const TlsFiles& tls_files) {
  mocap::daemon::ServerOptions options;
  options.config.listen = {"unix:" + daemon.socket_path,
                           "tls://" + std::string(kLoopbackAddress) + ":0"};
  mocap::daemon::TlsSettings tls;
  tls.certificate = tls_files.certificate;
  tls.private_key = tls_files.private_key;
  tls.origin = tls.certificate_origin = tls.private_key_origin = "fuzz_session";
  options.config.tls = std::move(tls);
  options.config.auth_token = std::string(kAuthToken);
  // Every wrong token of every input comes from one of two peers (this uid on the Unix socket,
  // 127.0.0.1 over TLS): a backoff of 1 ms keeps the delayed refusals exercised without the
  // default's seconds per input.
  options.config.access.auth_backoff_ms = 1;
  options.config.access.auth_backoff_max_ms = 1;
  options.config.max_connections = kMaxConnections;
  options.config.worker_threads = kWorkerThreads;
  return options;
}

// The port of the tls:// listener among the bound endpoints ("tls://127.0.0.1:40124").
std::uint16_t tls_port_of(const std::vector<std::string>& endpoints) {
  for (const std::string& endpoint : endpoints) {
    if (!endpoint.starts_with("tls://")) continue;
    const std::string_view port = std::string_view(endpoint).substr(endpoint.rfind(':') + 1);
    std::uint16_t value = 0;
    const auto [end, error] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (error == std::errc{} && end == port.data() + port.size() && value != 0) return value;
  }
  fail("the server reported no tls:// listener with a port");
}

ServedDaemon& served_daemon() {
  if (g_daemon) return *g_daemon;
  install_logger();
  auto* daemon = new ServedDaemon;
  std::string pattern =
      (std::filesystem::temp_directory_path() / "mocap-fuzz-session-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) fail("mkdtemp: " + std::string(std::strerror(errno)));
  daemon->dir = pattern;
  daemon->socket_path = (daemon->dir / "mocapd.sock").string();
  const TlsFiles tls_files = make_self_signed_certificate(daemon->dir);
  daemon->tls_client.ca_file = tls_files.certificate.string();

  const SavedSignalHandlers signals;
  try {
    daemon->server =
        std::make_unique<mocap::daemon::Server>(daemon->io, server_options(*daemon, tls_files));
    daemon->tls_port = tls_port_of(daemon->server->start());
  } catch (const std::exception& e) {
    fail(std::string("the server did not start: ") + e.what());
  }
  signals.restore();
  daemon->io_thread = std::thread(run_io, daemon);
  g_daemon = daemon;
  std::atexit([] {
    std::error_code ignored;
    std::filesystem::remove_all(g_daemon->dir, ignored);
  });
  return *daemon;
}

// ------------------------------------------------------------------------------ the input

class InputReader {
 public:
  InputReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool exhausted() const noexcept { return offset_ >= size_; }
  std::uint8_t u8() noexcept { return offset_ < size_ ? data_[offset_++] : 0; }
  std::uint16_t u16() noexcept { return static_cast<std::uint16_t>(little_endian(2)); }
  std::uint32_t u32() noexcept { return static_cast<std::uint32_t>(little_endian(4)); }
  std::uint64_t u64() noexcept { return little_endian(8); }
  std::string bytes(std::size_t count) {
    count = std::min(count, size_ - offset_);
    std::string out(reinterpret_cast<const char*>(data_ + offset_), count);
    offset_ += count;
    return out;
  }

 private:
  std::uint64_t little_endian(int byte_count) noexcept {
    std::uint64_t value = 0;
    for (int i = 0; i < byte_count; ++i) value |= std::uint64_t{u8()} << (8 * i);
    return value;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
};

// What a string field holds when the input asks for its usual value.
enum class StringRole { clip, token, client_name, text };

std::string usual_value(StringRole role) {
  switch (role) {
    case StringRole::clip:
      return std::string(mocap::daemon::kDemoClipName);
    case StringRole::token:
      return std::string(kWrongToken);
    case StringRole::client_name:
      return "fuzz_session";
    case StringRole::text:
      return "client-side failure";
  }
  return {};
}

// u8 selector: below 0x80 one of kCodePoints, else u32 % 0x110000 (surrogates moved up).
char32_t read_code_point(InputReader& in) {
  const std::uint8_t selector = in.u8();
  if (selector < 0x80) return kCodePoints[selector % kCodePoints.size()];
  char32_t code_point = in.u32() % 0x110000;
  if (code_point >= 0xD800 && code_point <= 0xDFFF) code_point += 0x800;
  return code_point;
}

std::string utf8_of(char32_t code_point) {
  std::string out;
  const auto byte = [&](std::uint32_t value) { out.push_back(static_cast<char>(value)); };
  if (code_point < 0x80) {
    byte(code_point);
  } else if (code_point < 0x800) {
    byte(0xC0 | (code_point >> 6));
    byte(0x80 | (code_point & 0x3F));
  } else if (code_point < 0x10000) {
    byte(0xE0 | (code_point >> 12));
    byte(0x80 | ((code_point >> 6) & 0x3F));
    byte(0x80 | (code_point & 0x3F));
  } else {
    byte(0xF0 | (code_point >> 18));
    byte(0x80 | ((code_point >> 12) & 0x3F));
    byte(0x80 | ((code_point >> 6) & 0x3F));
    byte(0x80 | (code_point & 0x3F));
  }
  return out;
}

std::string read_string(InputReader& in, StringRole role) {
  switch (in.u8() % 6) {
    case 0:
      return usual_value(role);
    case 1:
      return in.bytes(in.u8());
    case 2: {
      std::string text = in.bytes(in.u8() % 16);
      std::string pattern = in.bytes(in.u8() % 8 + 1);
      const std::size_t length = in.u16();
      if (pattern.empty()) pattern = "a";  // the input ran out
      while (text.size() < length) text += pattern;
      text.resize(length);
      return text;
    }
    case 3:
      return {};
    case 4:
      return usual_value(role) + in.bytes(in.u8() % 16);
    default: {
      std::string text = in.bytes(in.u8() % 16);
      const std::string code_point = utf8_of(read_code_point(in));
      const std::size_t length = in.u16();
      while (text.size() + code_point.size() <= length) text += code_point;
      return text;
    }
  }
}

double read_double(InputReader& in) {
  const std::uint8_t selector = in.u8();
  if (selector < 0x80) return kDoubles[selector % kDoubles.size()];
  return std::bit_cast<double>(in.u64());
}

// One payload, field by field as protocol/SPEC.md lays it out (little-endian).
class PayloadWriter {
 public:
  void u8(std::uint8_t value) { bytes_.push_back(std::byte{value}); }
  void u16(std::uint16_t value) { little_endian(value, 2); }
  void u32(std::uint32_t value) { little_endian(value, 4); }
  void u64(std::uint64_t value) { little_endian(value, 8); }
  void f64(double value) { u64(std::bit_cast<std::uint64_t>(value)); }
  // `str`: u16 byte length, then the bytes as they are (valid UTF-8 or not).
  void str(std::string_view text) {
    text = text.substr(0, std::numeric_limits<std::uint16_t>::max());
    u16(static_cast<std::uint16_t>(text.size()));
    raw(text);
  }
  void raw(std::string_view bytes) {
    const auto* first = reinterpret_cast<const std::byte*>(bytes.data());
    bytes_.insert(bytes_.end(), first, first + bytes.size());
  }
  const std::vector<std::byte>& bytes() const noexcept { return bytes_; }

 private:
  void little_endian(std::uint64_t value, int byte_count) {
    for (int i = 0; i < byte_count; ++i) u8(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  std::vector<std::byte> bytes_;
};

void append_frame(std::vector<std::byte>& out, std::uint16_t type_code, std::uint16_t flags,
                  std::uint32_t request_id, const std::vector<std::byte>& payload,
                  std::uint32_t declared_size) {
  std::array<std::byte, kHeaderSize> header{};
  write_header(FrameHeader{declared_size, type_code, flags, request_id}, header);
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), payload.begin(), payload.end());
}

void append_frame(std::vector<std::byte>& out, MessageType type, std::uint32_t request_id,
                  const PayloadWriter& payload) {
  append_frame(out, static_cast<std::uint16_t>(type), 0, request_id, payload.bytes(),
               static_cast<std::uint32_t>(payload.bytes().size()));
}

void write_bones(InputReader& in, PayloadWriter& payload) {
  const std::uint8_t count = in.u8();
  payload.u16(count);
  for (std::uint8_t i = 0; i < count; ++i) payload.u16(in.u8());
}

void write_times(InputReader& in, PayloadWriter& payload) {
  std::vector<double> values(in.u8() % 17);
  for (double& value : values) value = read_double(in);
  if (values.empty()) values.push_back(0.0);
  const std::uint32_t count = in.u16() % (kMaxQueryTimes + 1);
  payload.u32(count);
  for (std::uint32_t i = 0; i < count; ++i) payload.f64(values[i % values.size()]);
}

enum class Op : std::uint8_t {
  hello,
  list_clips,
  get_skeleton,
  query,
  subscribe,
  unsubscribe,
  time,
  stats,
  reload,
  rig_control,
  rig_playback,
  client_error,
  server_type,
  any_frame,
  raw_bytes,
  count
};

void write_request_fields(Op op, InputReader& in, PayloadWriter& payload) {
  switch (op) {
    case Op::hello: {
      const std::uint8_t versions = in.u8() % 70;  // SPEC allows 1-64
      payload.u16(versions);
      for (std::uint8_t i = 0; i < versions; ++i) payload.u16(in.u8());
      payload.str(read_string(in, StringRole::client_name));
      break;
    }
    case Op::get_skeleton:
      payload.str(read_string(in, StringRole::clip));
      break;
    case Op::query:
      payload.str(read_string(in, StringRole::clip));
      payload.u8(in.u8());  // mode
      payload.u8(in.u8());  // kind
      payload.u8(in.u8());  // flags
      write_bones(in, payload);
      write_times(in, payload);
      break;
    case Op::subscribe:
      payload.str(read_string(in, StringRole::clip));
      payload.u8(in.u8());           // mode
      payload.u8(in.u8());           // kind
      payload.u8(in.u8());           // flags
      payload.f64(read_double(in));  // rate_hz
      payload.f64(read_double(in));  // start_time
      payload.f64(read_double(in));  // speed
      write_bones(in, payload);
      break;
    case Op::unsubscribe:
      payload.u32(in.u8());
      break;
    case Op::time:
      payload.u64(in.u64());
      break;
    case Op::reload:
      payload.str(read_string(in, StringRole::token));
      break;
    case Op::rig_control:
      payload.str(read_string(in, StringRole::token));
      payload.u8(in.u8());  // command
      payload.f64(read_double(in));
      break;
    case Op::rig_playback:
      payload.str(read_string(in, StringRole::token));
      payload.str(read_string(in, StringRole::clip));
      payload.u8(in.u8());  // mode
      payload.f64(read_double(in));
      payload.u8(in.u8());  // loop
      break;
    case Op::client_error:
      payload.u16(in.u8());  // code
      payload.u16(in.u8());  // failed_type
      payload.str(read_string(in, StringRole::text));
      break;
    default:  // list_clips and stats have an empty payload
      break;
  }
}

MessageType request_type(Op op) {
  switch (op) {
    case Op::hello:
      return MessageType::hello;
    case Op::list_clips:
      return MessageType::list_clips;
    case Op::get_skeleton:
      return MessageType::get_skeleton;
    case Op::query:
      return MessageType::query;
    case Op::subscribe:
      return MessageType::subscribe;
    case Op::unsubscribe:
      return MessageType::unsubscribe;
    case Op::time:
      return MessageType::time_request;
    case Op::stats:
      return MessageType::stats_request;
    case Op::reload:
      return MessageType::reload;
    case Op::rig_control:
      return MessageType::rig_control;
    case Op::rig_playback:
      return MessageType::rig_playback;
    default:
      return MessageType::error;
  }
}

void append_operation(InputReader& in, std::vector<std::byte>& out) {
  const auto op = static_cast<Op>(in.u8() % static_cast<std::uint8_t>(Op::count));
  if (op == Op::raw_bytes) {
    PayloadWriter bytes;
    bytes.raw(in.bytes(in.u8()));
    out.insert(out.end(), bytes.bytes().begin(), bytes.bytes().end());
    return;
  }
  const std::uint32_t request_id = in.u8();
  PayloadWriter payload;
  if (op == Op::server_type) {
    const MessageType type = kServerTypes[in.u8() % kServerTypes.size()];
    payload.raw(in.bytes(in.u8()));
    append_frame(out, type, request_id, payload);
    return;
  }
  if (op == Op::any_frame) {
    const std::uint16_t type_code = in.u16();
    const std::uint16_t flags = in.u8();
    payload.raw(in.bytes(in.u16()));
    auto declared = static_cast<std::uint32_t>(payload.bytes().size());
    if (in.u8() % 2 == 1) declared = in.u32();
    append_frame(out, type_code, flags, request_id, payload.bytes(), declared);
    return;
  }
  write_request_fields(op, in, payload);
  append_frame(out, request_type(op), request_id, payload);
}

void append_message(std::vector<std::byte>& out, std::uint32_t request_id, Body body) {
  encode(Message{request_id, std::move(body)}, out);
}

void append_valid_hello(std::vector<std::byte>& out, std::uint32_t request_id) {
  append_message(out, request_id, Hello{{kProtocolVersion}, "fuzz_session"});
}

// ------------------------------------------------------------------------------ the wire

// Decodes everything the server sends and checks it is a server's frame.
class ReplyChecker {
 public:
  void expect_time_reply(std::uint32_t request_id) { awaited_time_reply_ = request_id; }
  bool time_reply_seen() const noexcept { return time_reply_seen_; }
  bool welcome_seen() const noexcept { return welcome_seen_; }

  // Bytes of a frame the server had not finished sending when the connection ended.
  std::size_t partial_frame_bytes() const noexcept { return parser_.buffered(); }

  void feed(std::span<const std::byte> bytes) {
    while (!bytes.empty()) {
      const ParseResult result = parser_.parse(bytes, message_);
      if (result.status == ParseStatus::need_more) return;
      if (result.status == ParseStatus::bad)
        fail("the server sent a frame that does not decode: " + result.reason);
      bytes = bytes.subspan(result.consumed);
      check(message_);
    }
  }

 private:
  void check(const Message& message) {
    const MessageType type = message_type(message.body);
    if (std::find(kServerTypes.begin(), kServerTypes.end(), type) == kServerTypes.end())
      fail("the server sent " + std::string(message_type_name(type)) + ", which only clients send");
    if (g_trace_replies) trace(message);
    if (const auto* welcome = std::get_if<Welcome>(&message.body)) {
      welcome_seen_ = true;
      // The replies after it are in the layouts of the version it picked (CLIPS differs).
      parser_.set_version(welcome->version);
    }
    if (type == MessageType::time_reply && awaited_time_reply_ == message.request_id)
      time_reply_seen_ = true;
  }

  static void trace(const Message& message) {
    std::string line = std::string(message_type_name(message_type(message.body))) +
                       " id=" + std::to_string(message.request_id);
    if (const auto* error = std::get_if<Error>(&message.body))
      line += " " + std::string(error_code_name(error->code)) + ": " + error->text.substr(0, 160);
    std::fprintf(stderr, "fuzz_session: reply %s\n", line.c_str());
  }

  FrameParser parser_;
  Message message_;
  std::int64_t awaited_time_reply_ = -1;
  bool time_reply_seen_ = false;
  bool welcome_seen_ = false;
};

enum class Ending { server_closed, time_reply, deadline };

// The client's end of a connection, non-blocking: plain bytes on the Unix socket, or TLS
// records over TCP. Connection::exchange drives both through these calls alone.
class ClientStream {
 public:
  enum class Status { done, would_block, closed };

  explicit ClientStream(mocap::net::OwnedFd fd) : fd_(std::move(fd)) {
    ::fcntl(fd_.get(), F_SETFL, ::fcntl(fd_.get(), F_GETFL) | O_NONBLOCK);
  }
  virtual ~ClientStream() = default;
  ClientStream(const ClientStream&) = delete;
  ClientStream& operator=(const ClientStream&) = delete;

  int fd() const noexcept { return fd_.get(); }
  // `done` with `got` > 0 bytes; `closed` at the end of the stream or when the server reset it
  // (closed with our bytes unread); `would_block`: poll(2) for input, then call again.
  virtual Status read_some(std::span<std::byte> buffer, std::size_t& got) = 0;
  // `done` with `wrote` bytes; `closed` once the server no longer reads (after a fatal framing
  // error); `would_block`: poll(2) for output, then call again from where the request got to.
  virtual Status write_some(std::span<const std::byte> bytes, std::size_t& wrote) = 0;
  // Ends the sending direction, so the server reads our last byte and then the end of the
  // stream; replies can still be read. `would_block`: call again once writable.
  virtual Status end_sending() = 0;

 private:
  mocap::net::OwnedFd fd_;
};

class PlainStream final : public ClientStream {
 public:
  using ClientStream::ClientStream;

  Status read_some(std::span<std::byte> buffer, std::size_t& got) override {
    const ssize_t result = ::recv(fd(), buffer.data(), buffer.size(), 0);
    if (result > 0) {
      got = static_cast<std::size_t>(result);
      return Status::done;
    }
    if (result < 0 && (errno == EAGAIN || errno == EINTR)) return Status::would_block;
    return Status::closed;
  }

  Status write_some(std::span<const std::byte> bytes, std::size_t& wrote) override {
    const ssize_t result = ::send(fd(), bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (result >= 0) {
      wrote = static_cast<std::size_t>(result);
      return Status::done;
    }
    return errno == EAGAIN || errno == EINTR ? Status::would_block : Status::closed;
  }

  Status end_sending() override {
    ::shutdown(fd(), SHUT_WR);
    return Status::done;
  }
};

class TlsStream final : public ClientStream {
 public:
  // Performs the handshake before `deadline` (net::TlsClient: the server's certificate must be
  // the one `options` trusts, for the endpoint's kLoopbackAddress). A failed or late handshake is
  // reported as a crash: the server accepts every connection with a handshake (refusals are
  // sent over TLS too).
  TlsStream(mocap::net::OwnedFd fd, const mocap::net::Endpoint& endpoint,
            const mocap::net::TlsClientOptions& options, Clock::time_point deadline)
      : ClientStream(std::move(fd)), tls_(handshake(this->fd(), endpoint, options, deadline)) {}

  Status read_some(std::span<std::byte> buffer, std::size_t& got) override {
    return status_of([&] { return tls_.read_some(buffer, got); }, "read");
  }

  Status write_some(std::span<const std::byte> bytes, std::size_t& wrote) override {
    return status_of([&] { return tls_.write_some(bytes, wrote); }, "write");
  }

  // close_notify only: read_some goes on until the server's end.
  Status end_sending() override {
    return status_of([&] { return tls_.shutdown(); }, "close_notify");
  }

 private:
  static mocap::net::TlsClient handshake(int fd, const mocap::net::Endpoint& endpoint,
                                         const mocap::net::TlsClientOptions& options,
                                         Clock::time_point deadline) {
    try {
      return mocap::net::TlsClient(fd, endpoint, options, deadline);
    } catch (const mocap::net::TlsError& e) {
      fail(e.what());
    }
  }

  // `would_block` while OpenSSL waits for the socket (poll(2) reports it: every record read is
  // drained before polling again), else `closed`: the end of the stream or a broken session.
  template <typename Call>
  static Status status_of(Call call, const char* what) {
    try {
      switch (call()) {
        case mocap::net::TlsClient::Status::done:
          return Status::done;
        case mocap::net::TlsClient::Status::want_read:
        case mocap::net::TlsClient::Status::want_write:
          return Status::would_block;
        case mocap::net::TlsClient::Status::closed:
          return Status::closed;
      }
    } catch (const mocap::net::TlsError& e) {
      if (g_trace_replies)
        std::fprintf(stderr, "fuzz_session: TLS %s ended the connection: %s\n", what, e.what());
    }
    return Status::closed;
  }

  mocap::net::TlsClient tls_;  // destroyed before ClientStream closes the socket
};

// A connected socket to `endpoint` before `deadline` (TCP_NODELAY for TCP: the handshake's
// flights and the small requests go out at once, as the server sends its own).
mocap::net::OwnedFd connect_before(const mocap::net::Endpoint& endpoint,
                                   Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
  try {
    return mocap::net::OwnedFd(mocap::net::connect_stream(
        endpoint, {.timeout = std::max(left, std::chrono::milliseconds(1))}));
  } catch (const mocap::net::ConnectError& e) {
    fail(e.what());
  }
}

// Which listener an input goes to (options bit 1).
enum class Route { unix_socket, tls };

const char* route_name(Route route) { return route == Route::tls ? "TLS" : "the Unix socket"; }

std::unique_ptr<ClientStream> open_stream(const ServedDaemon& daemon, Route route,
                                          Clock::time_point deadline) {
  using mocap::net::Endpoint;
  if (route == Route::unix_socket)
    return std::make_unique<PlainStream>(connect_before(
        Endpoint{.kind = Endpoint::Kind::unix_socket, .path = daemon.socket_path}, deadline));
  const Endpoint endpoint{
      .kind = Endpoint::Kind::tcp, .host = kLoopbackAddress, .port = daemon.tls_port, .tls = true};
  return std::make_unique<TlsStream>(connect_before(endpoint, deadline), endpoint,
                                     daemon.tls_client, deadline);
}

// A client connection to the daemon, non-blocking so that writing a large request never waits
// on a server that is itself waiting for us to read its answers.
class Connection {
 public:
  // Connects (and for TLS completes the handshake) before `deadline`.
  Connection(const ServedDaemon& daemon, Route route, Clock::time_point deadline)
      : stream_(open_stream(daemon, route, deadline)) {}

  // Sends `request` while feeding every reply to `replies`; after the last byte, ends the
  // sending direction when `half_close`. Returns once the server closes, the awaited TIME_REPLY
  // arrived, or at `deadline`.
  Ending exchange(std::span<const std::byte> request, bool half_close, Clock::time_point deadline,
                  ReplyChecker& replies) {
    std::size_t sent = 0;
    bool sending = true;  // until the last byte and (half_close) the end of the stream went
    while (true) {
      if (sending && sent == request.size())
        sending = half_close && stream_->end_sending() == ClientStream::Status::would_block;
      const auto now = Clock::now();
      if (now >= deadline) return Ending::deadline;
      const auto wait = std::chrono::ceil<std::chrono::milliseconds>(deadline - now);
      pollfd poll_fd{stream_->fd(), static_cast<short>(POLLIN | (sending ? POLLOUT : 0)), 0};
      const int ready = ::poll(&poll_fd, 1, static_cast<int>(wait.count()));
      if (ready < 0 && errno != EINTR) fail("poll: " + std::string(std::strerror(errno)));
      if (ready <= 0) continue;
      if (poll_fd.revents & (POLLIN | POLLHUP | POLLERR))
        if (const std::optional<Ending> ending = read_available(deadline, replies)) return *ending;
      if (sending && sent < request.size() && (poll_fd.revents & POLLOUT)) {
        std::size_t wrote = 0;
        const ClientStream::Status status = stream_->write_some(request.subspan(sent), wrote);
        if (status == ClientStream::Status::done) sent += wrote;
        // The server stopped reading (fatal framing error): read on.
        if (status == ClientStream::Status::closed) sending = false;
      }
    }
  }

 private:
  // Reads until the stream has nothing more for now: a TLS record can hold more than one read
  // takes, and poll(2) does not see what OpenSSL has already decrypted.
  std::optional<Ending> read_available(Clock::time_point deadline, ReplyChecker& replies) {
    while (Clock::now() < deadline) {
      std::size_t got = 0;
      switch (stream_->read_some(read_buffer_, got)) {
        case ClientStream::Status::done:
          replies.feed(std::span(read_buffer_.data(), got));
          if (replies.time_reply_seen()) return Ending::time_reply;
          break;
        case ClientStream::Status::would_block:
          return std::nullopt;
        case ClientStream::Status::closed:
          return Ending::server_closed;
      }
    }
    return std::nullopt;
  }

  std::unique_ptr<ClientStream> stream_;
  static inline std::array<std::byte, 256 * 1024> read_buffer_{};  // one input at a time
};

void wait_for_lingering_sessions(mocap::daemon::Server& server) {
  const auto deadline = Clock::now() + kLingerWaitTimeout;
  while (server.stats().connections_active.load() >= kMaxOpenSessions && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

// Returns once every job queued on the worker pool before the call has run (bounded), so what an
// input started there (QUERY batches) ends while that input is the current one: libFuzzer then
// records a crash in it with the input that caused it, not with a later (or an empty) one.
void wait_for_worker_pool(mocap::daemon::Server& server) {
  struct Rendezvous {
    std::mutex mutex;
    std::condition_variable changed;
    std::uint32_t arrived = 0;
    bool complete() const noexcept { return arrived == kWorkerThreads; }
  };
  auto rendezvous = std::make_shared<Rendezvous>();
  const auto deadline = Clock::now() + kWorkerWaitTimeout;
  for (std::uint32_t i = 0; i < kWorkerThreads; ++i) {
    // Each holds its thread until every thread holds one: then no earlier job is still running.
    asio::post(server.workers(), [rendezvous, deadline] {
      std::unique_lock lock(rendezvous->mutex);
      ++rendezvous->arrived;
      rendezvous->changed.notify_all();
      rendezvous->changed.wait_until(lock, deadline, [&] { return rendezvous->complete(); });
    });
  }
  std::unique_lock lock(rendezvous->mutex);
  rendezvous->changed.wait_until(lock, deadline, [&] { return rendezvous->complete(); });
}

// On a fresh connection over `route`, the one the input used.
void check_server_alive(const ServedDaemon& daemon, Route route) {
  std::vector<std::byte> request;
  append_valid_hello(request, 1);
  append_message(request, 2, TimeRequest{42});
  ReplyChecker replies;
  replies.expect_time_reply(2);
  const auto deadline = Clock::now() + kLivenessTimeout;
  Connection connection(daemon, route, deadline);
  const Ending ending = connection.exchange(request, false, deadline, replies);
  const std::string over = std::string(" over ") + route_name(route);
  if (ending == Ending::server_closed)
    fail("after the input the server closed a fresh connection" + over +
         " without answering HELLO + TIME");
  if (ending == Ending::deadline)
    fail("after the input the server did not answer HELLO + TIME" + over + " within 3 s");
  if (!replies.welcome_seen())
    fail("after the input the server answered TIME without WELCOME" + over);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ServedDaemon& daemon = served_daemon();
  wait_for_lingering_sessions(*daemon.server);

  InputReader in(data, size);
  const std::uint8_t options = in.u8();
  const Route route = (options & kOptionTls) != 0 ? Route::tls : Route::unix_socket;
  std::vector<std::byte> request;
  if ((options & kOptionNoHello) == 0) append_valid_hello(request, 0);
  for (std::size_t i = 0; i < kMaxOperations && !in.exhausted(); ++i) append_operation(in, request);

  {
    ReplyChecker replies;
    const auto deadline = Clock::now() + kExchangeTimeout;
    Connection connection(daemon, route, deadline);
    const Ending ending = connection.exchange(request, true, deadline, replies);
    if (g_trace_replies)
      std::fprintf(stderr,
                   "fuzz_session: sent %zu bytes over %s; %s, %zu bytes of a partial reply\n",
                   request.size(), route_name(route),
                   ending == Ending::deadline ? "gave up waiting" : "the server closed",
                   replies.partial_frame_bytes());
  }
  wait_for_worker_pool(*daemon.server);
  check_server_alive(daemon, route);
  return 0;
}
