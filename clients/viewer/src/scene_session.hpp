#pragma once
// Everything one displayed frame shows, fetched from the server: the clip's pose, the raw
// ghost (in loop mode the frame the loop phase came from, moved onto the cycle: loop_source.hpp),
// the --compare clip at the same time, the trails, the floor and the HUD's facts. The
// interactive window and --screenshot both draw from here, so they show the same thing.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "body_parts.hpp"
#include "clip_choice.hpp"
#include "hud_text.hpp"
#include "loop_source.hpp"
#include "motion_trails.hpp"
#include "pose_source.hpp"
#include "scene_renderer.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {

struct ShownClip {
  ClipChoice choice;
  SkeletonInfo skeleton;
  std::vector<BodySide> sides;
  std::vector<int> foot_bones;  // bones whose tips are foot points (body_parts.hpp)
};

struct FrameScene {
  PoseFrame pose;
  std::optional<PoseFrame> ghost;
  std::optional<PoseFrame> compare;  // already moved by the layout's offset
  std::vector<TrailDraw> trails;
  HudInfo hud;
};

class SceneSession {
 public:
  // Chooses the clip (and the compare clip), fetches the skeletons and the first pose at
  // `options.time` and finds the floor. Throws std::runtime_error naming what failed.
  SceneSession(PoseSource& source, const ViewerOptions& options);

  // The frame at `time` in `mode` (the main clip's; the compare clip follows it).
  FrameScene sample(double time, SampleMode mode, bool ghost);
  // What the renderer draws for `frame` (pointers into it).
  SceneContents contents(const FrameScene& frame) const;

  // The interactive panel's trail switch: 0 turns the trails off.
  void set_trail_seconds(double seconds) { trail_history_.set_window(seconds); }
  double trail_seconds() const { return trail_history_.window(); }

  const ShownClip& main() const { return main_; }
  const std::optional<ShownClip>& compare() const { return compare_; }
  SceneScale scale() const { return scale_; }
  const PoseFrame& first_pose() const { return first_pose_; }
  // Where the cameras look relative to the main root: halfway to the side-by-side figure.
  glm::dvec3 camera_shift() const { return 0.5 * compare_offset_; }

 private:
  ShownClip load_clip(const std::string& flag, const std::string& name,
                      std::optional<SampleMode> mode, bool mode_explicit, double time,
                      PoseFrame& first_pose);
  double lowest_raw_point();
  std::vector<PoseFrame> raw_frames(int first, int count);
  // Loop mode: the raw pose the loop phase came from, moved onto its cycle; nullopt in a
  // synthesised transition. Without a loop window (a version 1 server): the raw frame at `time`.
  std::optional<PoseFrame> loop_ghost(double time);
  std::vector<TrailDraw> trails(double time, SampleMode mode, const PoseFrame& pose);
  double compare_time(double time, SampleMode mode, SampleMode compare_mode) const;

  PoseSource& source_;
  ViewerOptions options_;
  ShownClip main_;
  std::optional<ShownClip> compare_;
  PoseFrame first_pose_;
  SceneScale scale_;
  glm::dvec3 compare_offset_{0.0};
  std::optional<glm::dvec3> loop_origin_;  // the loop's root at time 0, fetched once
  std::map<long, glm::dvec3> cycle_origins_;
  TrailHistory trail_history_;
  std::optional<SampleMode> trail_mode_;
};

}  // namespace mocap::viewer
