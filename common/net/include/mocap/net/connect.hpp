#pragma once
// The resolve + connect loop every client of mocapd uses (the C++ client library, mocapctl's
// bench connections, mocap-conformance).

#include <chrono>
#include <stdexcept>

#include "mocap/net/endpoint.hpp"

namespace mocap::net {

struct ConnectOptions {
  // The whole connect, over every address the host resolves to, ends within this.
  std::chrono::milliseconds timeout{5000};
  // > 0: SO_RCVBUF set before connecting, so TCP advertises a small window from the start
  // (slow-consumer tests). 0 leaves the kernel default.
  int receive_buffer_bytes = 0;
};

// "cannot connect to ENDPOINT: why" (why: "cannot resolve host: ...", an errno text, or
// "Connection timed out" when the timeout passed).
class ConnectError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A connected, blocking, close-on-exec stream socket; the caller owns the returned descriptor.
// TCP tries every address the host resolves to, in order, and sets TCP_NODELAY (SPEC.md
// section 1: POSE streams are many small latency-sensitive frames). A Unix socket whose listen
// backlog is full is retried until the timeout, as a blocking connect would wait. Throws
// ConnectError.
int connect_stream(const Endpoint& endpoint, const ConnectOptions& options);

}  // namespace mocap::net
