#pragma once
// The stream thread: every SUBSCRIBE stream of the server in one deadline heap, sampled,
// encoded and sent from one thread ("mocapd-stream") instead of an Asio timer and a strand hop
// per frame.
//
// Ownership (which thread touches what):
// * While a StreamEntry is registered, only the stream thread touches its Subscription
//   (schedule, sampler, queue). remove() returns only once the stream thread has let go of it
//   (it waits out a frame in progress); from then on the session may read and drain it.
// * Socket writes of a session, from either thread, go through its SessionOutput under its
//   mutex (stream_output.hpp).
// * The heaps and the registered/running flags are guarded by the engine mutex.
// * The stream thread talks back to a session only through StreamOwner, whose methods post to
//   the session's strand.
//
// Scheduling: frame n of a stream is due at start + n / rate (absolute deadlines, futex waits
// on CLOCK_MONOTONIC with 1 ns timer slack). Among streams that are due, the shortest period
// goes first (rate-monotonic), so a 1 kHz stream is not queued behind a thousand 120 Hz ones
// when the host runs late.

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server_stats.hpp"
#include "stream_output.hpp"
#include "subscription.hpp"

namespace mocap::daemon {

// The session side of a stream. Called on the stream thread: implementations only post.
class StreamOwner {
 public:
  virtual ~StreamOwner() = default;
  // SessionOutput::handoff holds bytes the socket did not take; busy is set.
  virtual void stream_output_waiting() = 0;
  // The stream left the engine by itself: finished (error empty) or failed while sampling.
  virtual void stream_ended(std::uint32_t subscription_id, std::string error) = 0;
  // A send failed with a connection error; the stream left the engine.
  virtual void stream_connection_lost() = 0;
};

class StreamEngine;

struct StreamEntry {
  StreamEntry(std::unique_ptr<Subscription> subscription, std::shared_ptr<SessionOutput> out,
              std::weak_ptr<StreamOwner> stream_owner)
      : stream(std::move(subscription)), output(std::move(out)), owner(std::move(stream_owner)) {}

  const std::unique_ptr<Subscription> stream;
  const std::shared_ptr<SessionOutput> output;
  const std::weak_ptr<StreamOwner> owner;

 private:
  friend class StreamEngine;
  // Guarded by the engine mutex.
  bool registered_ = false;
  bool running_ = false;
};

class StreamEngine {
 public:
  // realtime_priority > 0: the stream thread asks for SCHED_FIFO at that priority.
  explicit StreamEngine(ServerStats& stats, int realtime_priority = 0);
  ~StreamEngine();
  StreamEngine(const StreamEngine&) = delete;
  StreamEngine& operator=(const StreamEngine&) = delete;

  void start();
  // Joins the thread; streams still registered are dropped without being ticked again.
  void stop();

  // Registers the entry; its first frame is due at once.
  void add(const std::shared_ptr<StreamEntry>& entry);
  // Unregisters the entry (a no-op when it already left); once this returns the stream thread
  // no longer touches it. Never call from the stream thread.
  void remove(StreamEntry& entry);

 private:
  enum class TickResult { again, finished, failed, connection_lost, output_closed };

  // A heap element; the keys sit inline so heap operations do not chase entry pointers.
  struct Slot {
    SteadyClock::rep deadline;
    SteadyClock::rep period;
    std::shared_ptr<StreamEntry> entry;
  };
  static bool later_deadline(const Slot& a, const Slot& b) noexcept;
  static bool lower_priority(const Slot& a, const Slot& b) noexcept;

  void push_waiting(std::shared_ptr<StreamEntry> entry);  // under the lock
  void run();
  TickResult tick(StreamEntry& entry, std::string& error);

  ServerStats& stats_;
  const int realtime_priority_;
  std::mutex mutex_;
  std::condition_variable wake_;  // a stream was added, or stop
  std::condition_variable idle_;  // a frame of an entry being removed is done
  std::vector<Slot> waiting_;     // min-heap on deadline
  std::vector<Slot> due_;         // shortest period first, then deadline
  bool stopping_ = false;
  std::thread thread_;
  std::vector<std::byte> buffer_;  // stream thread only: the frames of one send
};

}  // namespace mocap::daemon
