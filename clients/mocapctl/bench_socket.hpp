#pragma once
// The socket calls both `mocapctl bench` wires share (SPEC.md frames in bench_connection.hpp,
// RESP in resp_connection.hpp): connecting, and the non-blocking send and receive the epoll
// loop drives.

#include <cstddef>
#include <span>
#include <vector>

#include "mocap/client/endpoint.hpp"

namespace mocap::ctl {

// A connected stream socket (blocking); client::ConnectionError when it cannot be made.
int connect_bench_socket(const client::Endpoint& endpoint, int timeout_ms);

// Sets O_NONBLOCK; client::ConnectionError on failure.
void make_non_blocking(int fd);

// Writes as much of `bytes` as the socket takes without blocking; returns the count written.
std::size_t send_available(int fd, std::span<const std::byte> bytes);

// One non-blocking recv into buffer[end..]; advances `end`, false when nothing had arrived.
// Throws client::ConnectionError when the peer closed the connection or recv failed.
bool receive_available(int fd, std::vector<std::byte>& buffer, std::size_t& end);

}  // namespace mocap::ctl
