#pragma once
// The same-run baseline of mocap-bench-stream: a bare server that does nothing but what a
// streaming server cannot avoid. One thread accepts the subscribers (HELLO + SUBSCRIBE answered
// with WELCOME + SUBSCRIBED), then, per rate, wakes at absolute deadlines (clock_nanosleep
// TIMER_ABSTIME) and sends one canned POSE frame (a real one taken from mocapd, restamped with
// sequence, server time and drop count) to every socket of that rate with a non-blocking send.
// A socket that cannot take the frame drops it, as SPEC.md 5.12 says for a slow consumer.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

namespace mocap::bench {

class CannedStreamServer {
 public:
  // Binds 127.0.0.1 on a free port; `pose_frame` is one encoded POSE frame.
  explicit CannedStreamServer(std::vector<std::byte> pose_frame);
  ~CannedStreamServer();
  CannedStreamServer(const CannedStreamServer&) = delete;
  CannedStreamServer& operator=(const CannedStreamServer&) = delete;

  std::string endpoint() const;
  // Starts the thread: it accepts `streams` subscribers, then sends until stop(). With
  // realtime_priority > 0 the thread runs SCHED_FIFO at that priority (as mocapd's single stream
  // thread or fast lane does with server.stream_realtime_priority), or the tool fails.
  void start(std::size_t streams, int realtime_priority = 0);
  void stop();

  // After stop(): frames sent and frames dropped at the sender (socket full).
  std::uint64_t frames_sent() const noexcept { return sent_; }
  std::uint64_t frames_dropped() const noexcept { return dropped_; }

 private:
  struct Stream {
    int fd = -1;
    std::uint32_t request_id = 0;
    std::uint64_t next_sequence = 0;
    std::uint64_t next_delivered = 0;
    std::vector<std::byte> unsent;  // tail of a frame the socket took only in part
  };
  struct RateGroup {
    double rate_hz = 0.0;
    std::int64_t period_ns = 0;
    std::int64_t start_ns = 0;
    std::uint64_t next_slot = 0;
    std::vector<std::size_t> streams;
  };

  void run(std::size_t streams);
  void accept_one();
  void tick(RateGroup& group, std::int64_t now);
  void send_to(Stream& stream, std::int64_t now, std::int64_t start_ns);

  std::vector<std::byte> frame_;
  int listen_fd_ = -1;
  std::uint16_t port_ = 0;
  std::vector<Stream> streams_;
  std::vector<RateGroup> groups_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::uint64_t sent_ = 0, dropped_ = 0;
};

}  // namespace mocap::bench
