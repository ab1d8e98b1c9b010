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
//
// Standby (StreamEngineOptions::standby_delay > 0): a second thread, "mocapd-standby", shares
// the first thread's heaps. The two are pinned to different CPUs, and the standby takes only
// streams overdue by the delay. On time, the first thread sends everything and the standby
// wakes and finds nothing to do. When the first thread's CPU stops for longer than a period,
// which a virtual machine's host does now and then for a millisecond or more, the standby sends
// the frame and the slot is not lost.
//
// Spin (StreamEngineOptions::spin > 0): the first thread wakes that long before each deadline
// and polls the clock until it. A timer wake-up takes ~20 us on a virtual machine and, now and
// then, 100 us or more under load; polling costs up to `spin` of CPU per deadline instead.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <latch>
#include <limits>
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

struct StreamEngineOptions {
  std::size_t threads = 1;  // at least 1; with 2 or more the first is the fast lane
  // > 0: the single thread or the fast lane asks for SCHED_FIFO at this priority (so does the
  // standby).
  int realtime_priority = 0;
  int bulk_realtime_priority = 0;  // > 0: the other threads ask for SCHED_FIFO at this one
  // > 0: start the standby; it sends what the first thread left overdue by this much.
  SteadyClock::duration standby_delay{0};
  // > 0: the single thread or the fast lane sleeps until this long before each deadline and
  // polls the clock for the rest, so the kernel's wake-up latency does not delay the frame.
  SteadyClock::duration spin{0};
};

class StreamEngine {
 public:
  explicit StreamEngine(ServerStats& stats, StreamEngineOptions options = {});
  ~StreamEngine();
  StreamEngine(const StreamEngine&) = delete;
  StreamEngine& operator=(const StreamEngine&) = delete;

  // Returns once every thread it started has its name, CPU and scheduling policy.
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
    // Each runner (the thread, its standby) waits on its own condition until the time it set in
    // wake_at (kNever: until notified; kAwake while it runs). Whoever puts a stream in the heap
    // wakes a runner only when that stream is due before the runner would look anyway.
    std::condition_variable wake;
    std::condition_variable standby_wake;
    SteadyClock::rep wake_at = kAwake;
    SteadyClock::rep standby_wake_at = kAwake;
    std::condition_variable idle;  // a frame of an entry being removed is done
    std::vector<Slot> waiting;     // min-heap on deadline
    std::vector<Slot> due;         // shortest period first, then deadline
    bool stopping = false;
    std::thread thread;
    std::thread standby;  // only for the first thread, with a standby delay
  };
  static constexpr SteadyClock::rep kAwake = std::numeric_limits<SteadyClock::rep>::min();
  static constexpr SteadyClock::rep kNever = std::numeric_limits<SteadyClock::rep>::max();

  // Under the thread's lock: puts the entry in the heap on its next deadline, then wakes a
  // runner that would otherwise look too late.
  void push_waiting(Thread& thread, std::shared_ptr<StreamEntry> entry) const;
  // Runs one stream thread, or the standby of threads_[0] (index kStandby). `cpu` >= 0 pins it.
  // Counts `configured` down once named, pinned and scheduled, then serves the heaps.
  void run(Thread& thread, std::size_t index, int cpu, std::latch& configured);
  void set_scheduling(const std::string& name, int priority, int cpu) const;
  // Sends the entry's due frame (and any still queued); `frames` counts the ones encoded.
  TickResult tick(StreamEntry& entry, std::vector<std::byte>& buffer, std::uint64_t& frames,
                  std::string& error);

  static constexpr std::size_t kStandby = static_cast<std::size_t>(-1);

  ServerStats& stats_;
  const StreamEngineOptions options_;
  std::vector<std::unique_ptr<Thread>> threads_;
  std::atomic<std::size_t> next_thread_{0};
  std::atomic<std::uint64_t> next_admission_{0};
};

}  // namespace mocap::daemon
