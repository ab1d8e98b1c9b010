#pragma once
// The clip library: immutable clips, shared by every session and swapped atomically on reload.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config.hpp"
#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::daemon {

// How the fitted and looped forms of a clip are built.
struct ClipBuildOptions {
  double fit_tolerance = 0.01;  // ASF length units
  LoopChoice loop;
};

// One served clip in its three forms. Never modified after construction, so any thread may
// read it while a shared_ptr keeps it alive (a reload does not disturb sessions still using
// the old clip).
struct LoadedClip {
  // Throws when the fit fails; a loop that cannot be built only leaves `loop` empty.
  LoadedClip(std::string clip_name, motion::AsfSkeleton asf_skeleton,
             const motion::AmcMotion& motion, double fps, const ClipBuildOptions& options);

  std::string name;
  motion::AsfSkeleton asf;  // values exactly as in the file, for SKELETON
  motion::Skeleton skeleton;
  motion::RawClip raw;
  motion::FittedClip fitted;
  std::optional<motion::LoopClip> loop;
  std::string loop_unavailable;  // why `loop` is empty: "loop = off" or the builder's reason
  // RMS and max over frames and channels of fit minus raw, channel units (angles wrapped).
  double fit_rms_error = 0.0;
  double fit_max_error = 0.0;
};

class ClipSet {
 public:
  explicit ClipSet(std::vector<std::shared_ptr<const LoadedClip>> clips);
  const std::vector<std::shared_ptr<const LoadedClip>>& clips() const noexcept { return clips_; }
  std::shared_ptr<const LoadedClip> find(std::string_view name) const noexcept;
  // The set's own pointer (no reference count touched), or nullptr.
  const std::shared_ptr<const LoadedClip>* lookup(std::string_view name) const noexcept;

 private:
  std::vector<std::shared_ptr<const LoadedClip>> clips_;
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

// The embedded demo: the synthetic skeleton running for four strides at 120 fps.
std::shared_ptr<const LoadedClip> make_demo_clip();

// Loads every clip (the demo when `specs` is empty). Throws std::runtime_error naming the clip
// and, for a bad file, file:line:column (motion::ParseError's message). Accepted means
// servable: names, skeletons and the set's CLIPS and STATS answers are checked against the
// wire's limits here, so no request can fail later because of what was loaded.
std::shared_ptr<const ClipSet> build_clip_set(const std::vector<ClipSpec>& specs);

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

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const ClipSet> current_;
  std::atomic<std::uint64_t> generation_{0};
};

}  // namespace mocap::daemon
