#include "stream_output.hpp"

#include <sys/socket.h>

#include <cerrno>

namespace mocap::daemon {

SendStatus send_nonblocking(int fd, std::span<const std::byte> bytes, std::size_t& sent) noexcept {
  sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n =
        ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return SendStatus::failed;
    return SendStatus::partial;  // the socket is full
  }
  return SendStatus::complete;
}

SendStatus SessionOutput::send_now(std::span<const std::byte> bytes, std::size_t& sent) noexcept {
  if (fd) return send_nonblocking(*fd, bytes, sent);
  sent = 0;
  return bytes.empty() ? SendStatus::complete : SendStatus::partial;
}

}  // namespace mocap::daemon
