#pragma once
// The clip library: immutable motion::Clips (raw, fitted and, when one was found, looped),
// shared by every session and swapped atomically on reload. A reload does not disturb sessions
// still using an old clip: a shared_ptr keeps it alive.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "config.hpp"
#include "mocap/motion/clip.hpp"

namespace mocap::daemon {

class ClipSet {
 public:
  // Names must be unique (the config guarantees it); `skipped`: the [library] files left out.
  explicit ClipSet(std::vector<std::shared_ptr<const motion::Clip>> clips,
                   std::vector<SkippedFile> skipped = {});
  const std::vector<std::shared_ptr<const motion::Clip>>& clips() const noexcept { return clips_; }
  std::shared_ptr<const motion::Clip> find(std::string_view name) const noexcept;
  // The set's own pointer (no reference count touched), or nullptr. A hash lookup: a library
  // serves thousands of clips and every QUERY names one.
  const std::shared_ptr<const motion::Clip>* lookup(std::string_view name) const noexcept;
  // Library files that failed to build (bad file, unservable skeleton), each with why.
  const std::vector<SkippedFile>& skipped() const noexcept { return skipped_; }

 private:
  std::vector<std::shared_ptr<const motion::Clip>> clips_;
  std::unordered_map<std::string_view, std::size_t> by_name_;  // views into clips_' names
  std::vector<SkippedFile> skipped_;
};

inline constexpr std::string_view kDemoClipName = "demo";

// The most bones a served skeleton may have: SKELETON's bone_count and every bone index on the
// wire are u16 (protocol/SPEC.md 5.7, 5.8).
inline constexpr std::size_t kMaxServedBones = 0xFFFF;
// Deepest chain mocapd loads (bones below the root): fitting time grows with chain depth, and a
// load must finish quickly enough never to hold up a reload or shutdown (docs/server.md).
inline constexpr std::size_t kMaxServedDepth = 256;
// Bytes of the 16 MiB STATS_REPLY payload kept for the server's own keys and the rig's; the
// clip entries (clip.NAME.*) must fit in the rest.
inline constexpr std::size_t kStatsReserveBytes = 1024 * 1024;

// The embedded demo: the synthetic skeleton running for four strides at 120 fps, fitted within
// 0.01 units, with an automatic loop.
std::shared_ptr<const motion::Clip> make_demo_clip();

// Loads every clip (the demo when `specs` is empty) on `threads` threads at once (0: one per
// core, std::thread::hardware_concurrency), logging progress each second. Throws
// std::runtime_error naming the clip and, for a bad file, file:line:column (motion::ParseError's
// message); a spec with skip_on_error is logged, left out and listed in skipped() instead, unless
// no clip is left at all. Accepted means servable: names, skeletons and the set's CLIPS and STATS
// answers are checked against the wire's limits here, so no request can fail later because of
// what was loaded.
// `cancelled` (may be null), once true, stops the threads taking further clips: the load then
// throws, so a shutdown need not wait for a library's reload to finish.
std::shared_ptr<const ClipSet> build_clip_set(const std::vector<ClipSpec>& specs,
                                              unsigned threads = 0,
                                              const std::atomic<bool>* cancelled = nullptr);

// Holder of the current clip set. load() gives a snapshot; replace() swaps it in atomically.
// A mutex, not std::atomic<std::shared_ptr>: libstdc++ 12's version releases its internal lock
// with a relaxed store after a load, which ThreadSanitizer reports as a race with a concurrent
// replace(); an uncontended mutex costs about the same as that lock.
class ClipStore {
 public:
  explicit ClipStore(std::shared_ptr<const ClipSet> initial) : current_(std::move(initial)) {}
  std::shared_ptr<const ClipSet> load() const {
    const std::lock_guard lock(mutex_);
    return current_;
  }
  void replace(std::shared_ptr<const ClipSet> next) {
    {
      const std::lock_guard lock(mutex_);
      current_.swap(next);
      generation_.fetch_add(1, std::memory_order_release);
    }
    // `next` now holds the old set: freed here, outside the lock, once no request holds it.
  }

  // Counts replace() calls, so a caller holding a snapshot can tell, without the lock, that it
  // is still the current set.
  std::uint64_t generation() const noexcept { return generation_.load(std::memory_order_acquire); }

  // Set at shutdown: a load still running (build_clip_set's `cancelled`) gives up.
  void cancel_loads() noexcept { loads_cancelled_.store(true, std::memory_order_relaxed); }
  const std::atomic<bool>& loads_cancelled() const noexcept { return loads_cancelled_; }

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const ClipSet> current_;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> loads_cancelled_{false};
};

}  // namespace mocap::daemon
