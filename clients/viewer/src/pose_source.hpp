#pragma once
// Where the viewer's poses come from. The viewer draws only what a PoseSource returns, so the
// renderer, cameras and screenshot path do not depend on the network layer. Every method
// throws std::runtime_error (naming what failed) instead of returning partial data.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace mocap::viewer {

enum class SampleMode { raw, fit, loop };

// Which raw frames a loop's cycle came from (CLIPS loop window, SPEC 5.5): cycle time u in
// [0, (last_frame - first_frame) / fps] plays raw frame first_frame + u * fps; the rest of the
// cycle, transition_s long (0 for a recorded window), is a synthesised transition.
struct LoopSourceWindow {
  int first_frame = 0;
  int last_frame = 0;
  double transition_s = 0.0;
};

struct ClipSummary {
  std::string name;
  double duration_s = 0.0;
  bool has_loop = false;
  double loop_period_s = 0.0;
  double fps = 0.0;  // of the raw frames
  int frame_count = 0;
  glm::dvec3 loop_stride{0.0};  // root displacement over cycle 0 (SPEC 4.4)
  double loop_yaw_per_cycle_rad = 0.0;
  // Absent from a version 1 server, which does not send it.
  std::optional<LoopSourceWindow> loop_window{};
};

struct SkeletonBone {
  std::string name;
  int parent = -1;  // index into SkeletonInfo::bones; -1 for the root
  // Rest pose as the ASF states it: the bone's world direction and its length.
  glm::dvec3 direction{0.0};
  double length = 0.0;
};

struct SkeletonInfo {
  std::string clip;
  std::vector<SkeletonBone> bones;  // [0] is the root
};

// World pose of every bone at one clip time (world units: the clip's ASF length units).
struct PoseFrame {
  double clip_time = 0.0;
  std::vector<glm::dvec3> origins;    // where each bone starts
  std::vector<glm::dquat> rotations;  // world rotation of each bone
  std::vector<glm::dvec3> tips;       // where each bone ends
};

struct RootSample {
  glm::dvec3 position{0.0};
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
};

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  virtual std::vector<ClipSummary> clips() = 0;
  virtual SkeletonInfo skeleton(const std::string& clip) = 0;
  virtual std::vector<PoseFrame> poses(const std::string& clip, SampleMode mode,
                                       std::span<const double> times) = 0;
  // Root only: cheap enough for the tracking camera's history (many times per call).
  virtual std::vector<RootSample> roots(const std::string& clip, SampleMode mode,
                                        std::span<const double> times) = 0;
  // Text for the status line ("connected to 127.0.0.1:47800").
  virtual std::string describe() const = 0;
};

const char* sample_mode_name(SampleMode mode);

}  // namespace mocap::viewer
