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
#include <optional>
#include <span>
#include <vector>

namespace mocap::daemon {

enum class SendStatus { complete, partial, failed };

struct SessionOutput {
  // No `socket_fd`: the bytes cannot be sent directly (TLS, session_stream.hpp).
  explicit SessionOutput(std::optional<int> socket_fd) : fd(socket_fd) {}

  // Under `mutex`: sends what the socket takes at once (send_nonblocking). Without a direct
  // descriptor it takes nothing (partial; complete for no bytes), which leaves the bytes to the
  // session's Asio write.
  SendStatus send_now(std::span<const std::byte> bytes, std::size_t& sent) noexcept;

  std::mutex mutex;
  const std::optional<int> fd;
  bool busy = false;    // guarded by mutex
  bool closed = false;  // guarded by mutex
  // Guarded by mutex: the unsent tail of the stream thread's last send, for the I/O thread to
  // write (busy is set with it).
  std::vector<std::byte> handoff;
};

// Non-blocking send of `bytes` on `fd` (MSG_DONTWAIT | MSG_NOSIGNAL, EINTR retried); `sent`
// is how many bytes the kernel took. `failed` means the connection is broken (errno is kept).
SendStatus send_nonblocking(int fd, std::span<const std::byte> bytes, std::size_t& sent) noexcept;

}  // namespace mocap::daemon
