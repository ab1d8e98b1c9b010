#include "stream_baseline.hpp"

#include <pthread.h>

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"
#include "net_common.hpp"

namespace mocap::bench {
namespace {

std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t deadline) noexcept {
  timespec ts{};
  ts.tv_sec = deadline / 1'000'000'000;
  ts.tv_nsec = deadline % 1'000'000'000;
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

CannedStreamServer::CannedStreamServer(std::vector<std::byte> pose_frame)
    : frame_(std::move(pose_frame)) {
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw ToolError("socket: " + std::string(std::strerror(errno)));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(listen_fd_, 4096) != 0 ||
      ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0)
    throw ToolError("baseline listen: " + std::string(std::strerror(errno)));
  port_ = ntohs(address.sin_port);
}

CannedStreamServer::~CannedStreamServer() {
  stop();
  for (Stream& stream : streams_) close_fd(stream.fd);
  close_fd(listen_fd_);
}

std::string CannedStreamServer::endpoint() const { return "127.0.0.1:" + std::to_string(port_); }

void CannedStreamServer::start(std::size_t streams, int realtime_priority) {
  thread_ = std::thread([this, streams, realtime_priority] {
    try {
      if (realtime_priority > 0) {
        sched_param param{};
        param.sched_priority = realtime_priority;
        if (const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param))
          throw ToolError("SCHED_FIFO " + std::to_string(realtime_priority) + ": " +
                          std::strerror(error));
      }
      run(streams);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "mocap-bench-stream baseline: %s\n", e.what());
    }
  });
}

void CannedStreamServer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void CannedStreamServer::accept_one() {
  pollfd ready{listen_fd_, POLLIN, 0};
  if (::poll(&ready, 1, 30000) <= 0) throw ToolError("baseline: no subscriber within 30 s");
  Stream stream;
  stream.fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (stream.fd < 0) throw ToolError("accept: " + std::string(std::strerror(errno)));
  // HELLO then SUBSCRIBE, answered as mocapd answers them.
  FrameSplitter in;
  protocol::Body body;
  std::uint32_t hello_id = 0;
  double rate = 0.0;
  while (rate <= 0.0) {
    auto frame = in.next();
    if (!frame) {
      const auto space = in.space();
      const ssize_t n = ::recv(stream.fd, space.data(), space.size(), 0);
      if (n <= 0) throw ToolError("baseline: a subscriber hung up during its handshake");
      in.commit(static_cast<std::size_t>(n));
      continue;
    }
    const auto type = protocol::message_type_from_code(frame->header.type_code);
    if (!type || protocol::decode_payload(*type, frame->payload, body))
      throw ToolError("baseline: bad request frame");
    if (std::holds_alternative<protocol::Hello>(body)) hello_id = frame->header.request_id;
    if (const auto* subscribe = std::get_if<protocol::Subscribe>(&body)) {
      rate = std::clamp(subscribe->rate_hz, 1.0, 2000.0);
      stream.request_id = frame->header.request_id;
    }
  }
  protocol::Welcome welcome;
  welcome.version = protocol::kProtocolVersion;
  welcome.max_payload_size = protocol::kMaxPayloadSize;
  welcome.server_name = "mocap-bench-stream baseline";
  welcome.capabilities = {"subscribe"};
  auto reply = encode_frame(hello_id, welcome);
  const auto subscribed = encode_frame(stream.request_id, protocol::Subscribed{1, rate});
  reply.insert(reply.end(), subscribed.begin(), subscribed.end());
  write_all(stream.fd, reply);
  set_nonblocking(stream.fd);
  auto group = std::find_if(groups_.begin(), groups_.end(),
                            [&](const RateGroup& g) { return g.rate_hz == rate; });
  if (group == groups_.end()) {
    groups_.push_back(RateGroup{rate, static_cast<std::int64_t>(1e9 / rate), 0, 0, {}});
    group = groups_.end() - 1;
  }
  group->streams.push_back(streams_.size());
  streams_.push_back(std::move(stream));
}

void CannedStreamServer::send_to(Stream& stream, std::int64_t now, std::int64_t start_ns) {
  if (stream.fd < 0) return;
  const std::uint64_t sequence = stream.next_sequence++;
  if (!stream.unsent.empty()) {
    const ssize_t n =
        ::send(stream.fd, stream.unsent.data(), stream.unsent.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) stream.unsent.erase(stream.unsent.begin(), stream.unsent.begin() + n);
    if (!stream.unsent.empty()) {
      ++dropped_;  // still busy with the previous frame: this one is dropped
      return;
    }
  }
  const protocol::PoseStamp stamp{
      .subscription_id = 1,
      .sequence = sequence,
      .server_time_ns = static_cast<std::uint64_t>(now),
      .clip_time = static_cast<double>(now - start_ns) * 1e-9,
      .dropped_frames = static_cast<std::uint32_t>(sequence - stream.next_delivered)};
  protocol::overwrite_pose_stamp(frame_, stream.request_id, stamp);
  const ssize_t n = ::send(stream.fd, frame_.data(), frame_.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      ++dropped_;
      return;
    }
    close_fd(stream.fd);  // the reader is gone
    stream.fd = -1;
    return;
  }
  stream.next_delivered = sequence + 1;
  ++sent_;
  if (static_cast<std::size_t>(n) < frame_.size())
    stream.unsent.assign(frame_.begin() + n, frame_.end());
}

void CannedStreamServer::tick(RateGroup& group, std::int64_t now) {
  // Slots missed while this thread was not running are skipped, as mocapd does.
  const auto current = static_cast<std::uint64_t>((now - group.start_ns) / group.period_ns);
  const std::uint64_t slot = std::max(group.next_slot, current);
  for (const std::size_t index : group.streams) {
    Stream& stream = streams_[index];
    const std::uint64_t missed = slot - group.next_slot;
    stream.next_sequence += missed;
    dropped_ += missed;
    send_to(stream, now, group.start_ns);
  }
  group.next_slot = slot + 1;
}

void CannedStreamServer::run(std::size_t streams) {
  for (std::size_t i = 0; i < streams && !stop_; ++i) accept_one();
  const std::int64_t start = monotonic_now_ns();
  for (RateGroup& group : groups_) group.start_ns = start;
  while (!stop_ && !groups_.empty()) {
    RateGroup* due = &groups_.front();
    for (RateGroup& group : groups_)
      if (group.start_ns + static_cast<std::int64_t>(group.next_slot) * group.period_ns <
          due->start_ns + static_cast<std::int64_t>(due->next_slot) * due->period_ns)
        due = &group;
    sleep_until_ns(due->start_ns + static_cast<std::int64_t>(due->next_slot) * due->period_ns);
    tick(*due, monotonic_now_ns());
  }
}

}  // namespace mocap::bench
