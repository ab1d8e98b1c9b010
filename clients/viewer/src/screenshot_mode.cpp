#include "screenshot_mode.hpp"

#include <array>
#include <optional>
#include <stdexcept>
#include <string>

#include "camera_dump.hpp"
#include "clip_choice.hpp"
#include "gl_window.hpp"
#include "offscreen_target.hpp"
#include "png_writer.hpp"
#include "scene_framing.hpp"
#include "scene_renderer.hpp"

namespace mocap::viewer {

void take_screenshot(PoseSource& source, const ViewerOptions& options) {
  ClipChoice choice = choose_clip(source.clips(), options.clip, options.mode);
  const SkeletonInfo skeleton = source.skeleton(choice.clip.name);
  const std::array<double, 1> times{options.time};
  const PoseFrame pose =
      first_pose_with_fallback(source, choice, options.mode.has_value(), options.time);
  if (pose.tips.size() != skeleton.bones.size())
    throw std::runtime_error("clip \"" + choice.clip.name + "\": pose has " +
                             std::to_string(pose.tips.size()) + " bones, skeleton " +
                             std::to_string(skeleton.bones.size()));
  std::optional<PoseFrame> ghost;
  if (options.ghost && choice.mode != SampleMode::raw)
    ghost = source.poses(choice.clip.name, SampleMode::raw, times).at(0);

  const SceneScale scale = scale_for(pose);
  CameraPose camera_pose;
  if (options.camera == CameraKind::track)
    camera_pose = warmed_tracking_camera(source, choice.clip.name, choice.mode, options.time,
                                         tracking_settings_for(scale, pose))
                      .pose();
  else
    camera_pose = orbit_camera_for(scale, pose).pose();

  const Lens lens;
  const glm::dmat4 view = view_matrix(camera_pose);
  const double aspect = static_cast<double>(options.width) / options.height;
  const glm::dmat4 projection = projection_matrix(lens, aspect);

  // The window only carries the context; the image comes from the FBO at the exact size.
  GlWindow window(64, 64, "mocap-view screenshot", false);
  SceneRenderer renderer;
  OffscreenTarget target(options.width, options.height);
  target.bind();
  renderer.render(glm::mat4(view), glm::mat4(projection), glm::vec3(camera_pose.eye), scale,
                  glm::vec3(camera_pose.target), pose, ghost ? &*ghost : nullptr);
  glFinish();
  write_png_rgba(options.screenshot_path, options.width, options.height, target.read_rgba());

  if (!options.dump_camera_path.empty()) {
    CameraDump dump;
    dump.clip = choice.clip.name;
    dump.mode = sample_mode_name(choice.mode);
    dump.camera = options.camera == CameraKind::track ? "track" : "orbit";
    dump.time = options.time;
    dump.width = options.width;
    dump.height = options.height;
    dump.pose = camera_pose;
    dump.view = view;
    dump.projection = projection;
    write_camera_json(options.dump_camera_path, dump);
  }
}

}  // namespace mocap::viewer
