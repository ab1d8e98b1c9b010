#include "screenshot_mode.hpp"

#include <stdexcept>
#include <string>

#include "camera_dump.hpp"
#include "gl_window.hpp"
#include "offscreen_target.hpp"
#include "png_writer.hpp"
#include "scene_framing.hpp"
#include "scene_renderer.hpp"
#include "scene_session.hpp"
#include "text_overlay.hpp"

namespace mocap::viewer {

void take_screenshot(PoseSource& source, const ViewerOptions& options) {
  SceneSession session(source, options);
  const ClipChoice& choice = session.main().choice;
  const FrameScene frame = session.sample(options.time, choice.mode, options.ghost);

  const SceneScale scale = session.scale();
  PoseFrame framed = session.first_pose();
  for (glm::dvec3& origin : framed.origins) origin += session.camera_shift();
  CameraPose camera_pose;
  if (options.camera == CameraKind::track)
    camera_pose =
        warmed_tracking_camera(source, choice.clip.name, choice.mode, options.time,
                               tracking_settings_for(scale, framed), session.camera_shift())
            .pose();
  else
    camera_pose = orbit_camera_for(scale, framed).pose();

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
                  glm::vec3(camera_pose.target), session.contents(frame));
  if (options.hud || options.bone_names) {
    OffscreenTextOverlay overlay;
    overlay.render(options.width, options.height, [&](ImDrawList& draw_list) {
      if (options.bone_names)
        draw_labels(draw_list, bone_name_labels(frame.pose, session.main().skeleton,
                                                projection * view, options.width, options.height));
      if (options.hud)
        draw_hud(draw_list, hud_lines(frame.hud),
                 ImVec2(static_cast<float>(options.width), static_cast<float>(options.height)));
    });
  }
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
    dump.floor_height = scale.ground_height;
    dump.pose = camera_pose;
    dump.view = view;
    dump.projection = projection;
    write_camera_json(options.dump_camera_path, dump);
  }
}

}  // namespace mocap::viewer
