#include "listener.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <asio/ip/tcp.hpp>
#include <asio/local/stream_protocol.hpp>

namespace mocap::daemon {
namespace {

asio::generic::stream_protocol::endpoint resolve_endpoint(asio::io_context& io,
                                                          const EndpointSpec& spec) {
  if (spec.kind == EndpointSpec::Kind::unix_socket)
    return asio::local::stream_protocol::endpoint(spec.path);
  asio::error_code ec;
  const asio::ip::address address = asio::ip::make_address(spec.host, ec);
  if (!ec) return asio::ip::tcp::endpoint(address, spec.port);
  asio::ip::tcp::resolver resolver(io);
  const auto results =
      resolver.resolve(spec.host, std::to_string(spec.port), asio::ip::tcp::resolver::passive, ec);
  if (ec || results.empty())
    throw std::runtime_error(
        fmt::format("listen {}:{}: cannot resolve host: {}", spec.host, spec.port, ec.message()));
  return results.begin()->endpoint();
}

void remove_stale_unix_socket(const std::string& path) {
  struct stat info {};
  if (::lstat(path.c_str(), &info) != 0) return;
  if (!S_ISSOCK(info.st_mode))
    throw std::runtime_error(fmt::format(
        "listen unix:{}: path exists and is not a socket; refusing to remove it", path));
  std::filesystem::remove(path);
}

}  // namespace

std::string peer_of(StreamSocket& socket) {
  const int fd = socket.native_handle();
  sockaddr_storage address{};
  socklen_t size = sizeof address;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&address), &size) != 0) return "?";
  char text[INET6_ADDRSTRLEN] = {};
  const auto spell = [&](int family, const void* bytes) -> std::string {
    return ::inet_ntop(family, bytes, text, sizeof text) != nullptr ? text : "?";
  };
  if (address.ss_family == AF_INET) {
    sockaddr_in v4{};
    std::memcpy(&v4, &address, sizeof v4);
    return spell(AF_INET, &v4.sin_addr);
  }
  if (address.ss_family == AF_INET6) {
    sockaddr_in6 v6{};
    std::memcpy(&v6, &address, sizeof v6);
    // A v4 client reaching a dual-stack listener is the same peer as over a v4 listener.
    if (IN6_IS_ADDR_V4MAPPED(&v6.sin6_addr)) return spell(AF_INET, &v6.sin6_addr.s6_addr[12]);
    return spell(AF_INET6, &v6.sin6_addr);
  }
  if (address.ss_family == AF_UNIX) {
    // A Unix socket carries no address worth counting; the kernel vouches for the user.
    ucred credentials{};
    socklen_t length = sizeof credentials;
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &credentials, &length) != 0) return "?";
    return fmt::format("uid {}", credentials.uid);
  }
  return "?";
}

Listener::Listener(asio::io_context& io, const EndpointSpec& spec, AcceptHandler on_accept)
    : io_(io), spec_(spec), acceptor_(io), retry_timer_(io), on_accept_(std::move(on_accept)) {
  const std::string label = spec.to_string();
  try {
    if (spec.kind == EndpointSpec::Kind::unix_socket) remove_stale_unix_socket(spec.path);
    const auto endpoint = resolve_endpoint(io, spec);
    acceptor_.open(endpoint.protocol());
    if (spec.kind == EndpointSpec::Kind::tcp) {
      acceptor_.set_option(asio::socket_base::reuse_address(true));
      if (endpoint.protocol().family() == AF_INET6) {
        // A v6 listener serves only v6 so that a v4 listener on the same port can coexist.
        const int only_v6 = 1;
        ::setsockopt(acceptor_.native_handle(), IPPROTO_IPV6, IPV6_V6ONLY, &only_v6,
                     sizeof only_v6);
      }
    }
    acceptor_.bind(endpoint);
    acceptor_.listen(asio::socket_base::max_listen_connections);
  } catch (const asio::system_error& e) {
    throw std::runtime_error(fmt::format("listen {}: {}", label, e.code().message()));
  }
  if (spec.kind == EndpointSpec::Kind::unix_socket) {
    bound_ = "unix:" + spec.path;
  } else {
    // The generic endpoint holds a sockaddr_in/in6; reinterpret it to print the real port.
    const auto local = acceptor_.local_endpoint();
    asio::ip::tcp::endpoint tcp;
    std::memcpy(tcp.data(), local.data(), std::min<std::size_t>(local.size(), tcp.capacity()));
    tcp.resize(local.size());
    bound_ =
        net::Endpoint{net::Endpoint::Kind::tcp, tcp.address().to_string(), tcp.port(), {}, spec.tls}
            .to_string();
    const asio::ip::address address = tcp.address();
    // An IPv4-mapped loopback address ([::ffff:127.0.0.1]) is loopback too.
    const bool loopback =
        address.is_loopback() ||
        (address.is_v6() && address.to_v6().is_v4_mapped() &&
         asio::ip::make_address_v4(asio::ip::v4_mapped, address.to_v6()).is_loopback());
    reachable_off_machine_ = !loopback;
  }
}

Listener::~Listener() {
  stop();
  if (spec_.kind == EndpointSpec::Kind::unix_socket) {
    std::error_code ignored;
    std::filesystem::remove(spec_.path, ignored);
  }
}

void Listener::start() { accept_next(); }

void Listener::stop() {
  if (stopped_) return;
  stopped_ = true;
  asio::error_code ignored;
  acceptor_.close(ignored);
  retry_timer_.cancel();
}

void Listener::accept_next() {
  acceptor_.async_accept([this](const asio::error_code& ec, StreamSocket socket) {
    if (stopped_ || ec == asio::error::operation_aborted) return;
    if (ec) {
      // EMFILE and friends: log, back off briefly (no busy loop) and keep accepting.
      spdlog::warn("accept on {}: {}", bound_, ec.message());
      retry_timer_.expires_after(std::chrono::milliseconds(100));
      retry_timer_.async_wait([this](const asio::error_code& wait_ec) {
        if (!wait_ec && !stopped_) accept_next();
      });
      return;
    } else {
      try {
        on_accept_(std::move(socket), spec_.kind == EndpointSpec::Kind::tcp);
      } catch (const std::exception& e) {
        // One failed connection must not stop this listener from accepting the next.
        spdlog::error("accept on {}: {}", bound_, e.what());
      }
    }
    accept_next();
  });
}

}  // namespace mocap::daemon
