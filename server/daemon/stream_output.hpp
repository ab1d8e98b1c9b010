#pragma once
// The write side of one connection, shared by the session (I/O thread: replies) and the stream
// thread (POSE frames). Whoever sends holds `mutex` for the whole non-blocking send, so a frame
// never interleaves with part of a reply. `busy` means bytes are waiting for an Asio write on
// the I/O thread (a reply or frames the socket did not take at once): until it is written
// nothing else may be sent, so the stream thread then keeps frames in the streams' drop-oldest
// queues. `closed` is set by the session before it closes the socket, so the stream thread
// never sends on a closed (or reused) descriptor.

#include <cstddef>
#include <mutex>
#include <span>
#include <vector>

namespace mocap::daemon {

struct SessionOutput {
  // `socket_fd` -1: the bytes cannot be sent directly (TLS, session_stream.hpp), so every send
  // is a partial one of 0 bytes that leaves them to the session's Asio write.
  explicit SessionOutput(int socket_fd) : fd(socket_fd) {}

  std::mutex mutex;
  const int fd;
  bool busy = false;    // guarded by mutex
  bool closed = false;  // guarded by mutex
  // Guarded by mutex: the unsent tail of the stream thread's last send, for the I/O thread to
  // write (busy is set with it).
  std::vector<std::byte> handoff;
};

enum class SendStatus { complete, partial, failed };

// Non-blocking send of `bytes` on `fd` (MSG_DONTWAIT | MSG_NOSIGNAL, EINTR retried); `sent`
// is how many bytes the kernel took. `failed` means the connection is broken (errno is kept).
// `fd` -1 takes nothing: partial (complete for no bytes).
SendStatus send_nonblocking(int fd, std::span<const std::byte> bytes, std::size_t& sent) noexcept;

}  // namespace mocap::daemon
