#pragma once
// The stream threads: every SUBSCRIBE stream of the server in a deadline heap, sampled, encoded
// and sent from a stream thread ("mocapd-stream", or "mocapd-stream-N" with several) instead of
// an Asio timer and a strand hop per frame. With several threads (server.stream_threads) each
// has its own heap and lock, and streams are dealt to them in turn.
//
// Ownership (which thread touches what):
// * While a StreamEntry is registered, only the stream thread touches its Subscription
//   (schedule, sampler, queue). remove() returns only once its stream thread has let go of it
//   (it waits out a frame in progress); from then on the session may read and drain it.
// * Socket writes of a session, from either thread, go through its SessionOutput under its
//   mutex (stream_output.hpp).
// * A thread's heaps and its entries' registered/running flags are guarded by its mutex.
// * The stream thread talks back to a session only through StreamOwner, whose methods post to
//   the session's strand.
//
// Scheduling: a stream's frames are due on its rate's grid (subscription.hpp; absolute
// deadlines, futex waits on CLOCK_MONOTONIC with 1 ns timer slack). Among streams that are
// due, the shortest period goes first (rate-monotonic), so a 1 kHz stream is not queued behind
// a thousand 120 Hz ones when the host runs late; streams due at the same instant go in the
// order they were added, the same every tick, so a stream's place in its rate's burst (and so
// its interval) stays steady.

#include <atomic>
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
  std::size_t thread_index_ = 0;  // which stream thread; set by add() before it is shared
  std::uint64_t admission_ = 0;   // add() order: ties among equal deadlines; set with it
  // Guarded by that thread's mutex.
  bool registered_ = false;
  bool running_ = false;
};

// With more than one stream thread, streams at this rate or above get the first thread to
// themselves.
inline constexpr double kFastStreamHz = 250.0;

class StreamEngine {
 public:
  // `threads` stream threads (at least 1). realtime_priority > 0: the single thread or the fast
  // lane asks for SCHED_FIFO at that priority; bulk_realtime_priority > 0: the other threads
  // do, at theirs.
  explicit StreamEngine(ServerStats& stats, int realtime_priority = 0, std::size_t threads = 1,
                        int bulk_realtime_priority = 0);
  ~StreamEngine();
  StreamEngine(const StreamEngine&) = delete;
  StreamEngine& operator=(const StreamEngine&) = delete;

  void start();
  // Joins the threads; streams still registered are dropped without being ticked again.
  void stop();

  // Registers the entry with the next stream thread in turn; its first frame is due at once.
  void add(const std::shared_ptr<StreamEntry>& entry);
  // Unregisters the entry (a no-op when it already left); once this returns the stream thread
  // no longer touches it. Never call from a stream thread.
  void remove(StreamEntry& entry);

 private:
  enum class TickResult { again, finished, failed, connection_lost, output_closed };

  // A heap element; the keys sit inline so heap operations do not chase entry pointers.
  struct Slot {
    SteadyClock::rep deadline;
    SteadyClock::rep period;
    std::uint64_t admission;
    std::shared_ptr<StreamEntry> entry;
  };
  static bool later_deadline(const Slot& a, const Slot& b) noexcept;
  static bool lower_priority(const Slot& a, const Slot& b) noexcept;

  // One stream thread and what it owns.
  struct Thread {
    std::mutex mutex;
    std::condition_variable wake;  // a stream was added, or stop
    std::condition_variable idle;  // a frame of an entry being removed is done
    std::vector<Slot> waiting;     // min-heap on deadline
    std::vector<Slot> due;         // shortest period first, then deadline
    bool stopping = false;
    std::vector<std::byte> buffer;  // the frames of one send
    std::thread thread;
  };

  static void push_waiting(Thread& thread, std::shared_ptr<StreamEntry> entry);  // under its lock
  void run(Thread& thread, std::size_t index);
  TickResult tick(Thread& thread, StreamEntry& entry, std::string& error);

  ServerStats& stats_;
  const int realtime_priority_;
  const int bulk_realtime_priority_;
  std::vector<std::unique_ptr<Thread>> threads_;
  std::atomic<std::size_t> next_thread_{0};
  std::atomic<std::uint64_t> next_admission_{0};
};

}  // namespace mocap::daemon
