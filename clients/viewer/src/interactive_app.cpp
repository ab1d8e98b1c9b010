#include "interactive_app.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include <epoxy/gl.h>
// epoxy first: GLFW must not include the system GL header.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "clip_choice.hpp"
#include "gl_window.hpp"
#include "playback.hpp"
#include "playback_panel.hpp"
#include "scene_framing.hpp"
#include "scene_renderer.hpp"

namespace mocap::viewer {

namespace {

constexpr double kRetrySeconds = 1.0;

struct MouseState {
  double scroll = 0.0;  // accumulated wheel steps since the last frame
};

void on_scroll(GLFWwindow* window, double, double y_offset) {
  static_cast<MouseState*>(glfwGetWindowUserPointer(window))->scroll += y_offset;
}

class ImGuiSession {
 public:
  explicit ImGuiSession(GLFWwindow* window) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;        // no imgui.ini next to wherever we were started
    ImGui_ImplGlfw_InitForOpenGL(window, true);  // chains to our scroll callback
    ImGui_ImplOpenGL3_Init("#version 330 core");
  }
  ~ImGuiSession() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  ImGuiSession(const ImGuiSession&) = delete;
  ImGuiSession& operator=(const ImGuiSession&) = delete;
};

}  // namespace

int run_interactive(PoseSource& source, const ViewerOptions& options) {
  GlWindow window(options.width, options.height, "mocap-view " + options.server, true);
  GLFWwindow* handle = window.handle();
  glfwSwapInterval(1);  // one query per displayed frame, at the display's refresh rate
  MouseState mouse;
  glfwSetWindowUserPointer(handle, &mouse);
  glfwSetScrollCallback(handle, on_scroll);
  ImGuiSession imgui(handle);
  SceneRenderer renderer;

  Playback playback;
  PanelState panel;
  panel.camera = options.camera;
  panel.ghost = options.ghost;
  std::optional<ClipChoice> choice;
  std::optional<SceneScale> scale;
  std::optional<PoseFrame> pose;
  std::optional<PoseFrame> ghost;
  std::optional<OrbitCamera> orbit;
  TrackingCamera tracking;
  std::string error;
  bool announced = false;
  double retry_at = 0.0;
  double last_time = glfwGetTime();
  double last_cursor_x = 0.0;
  double last_cursor_y = 0.0;
  glfwGetCursorPos(handle, &last_cursor_x, &last_cursor_y);
  const Lens lens;

  while (!glfwWindowShouldClose(handle)) {
    glfwPollEvents();
    const double now = glfwGetTime();
    const double dt = now - last_time;
    last_time = now;

    // Server work: connect (or reconnect) and sample. Failures are shown and retried.
    if (now >= retry_at) {
      try {
        if (!choice) {
          choice = choose_clip(source.clips(), options.clip, options.mode);
          source.skeleton(choice->clip.name);
          first_pose_with_fallback(source, *choice, options.mode.has_value(), options.time);
          // After a reconnect to the same clip, carry on at the same time (the mode is chosen
          // afresh: the restarted server may not offer the previous one).
          const bool same_clip = playback.clip().name == choice->clip.name;
          const double resume_time = same_clip ? playback.time() : options.time;
          playback.set_clip(choice->clip, choice->mode);
          playback.seek(resume_time);
          if (!same_clip) scale.reset();
        }
        playback.advance(dt);
        const std::array<double, 1> times{playback.time()};
        pose = source.poses(choice->clip.name, playback.mode(), times).at(0);
        if (!scale) {
          scale = scale_for(*pose);
          tracking = TrackingCamera(tracking_settings_for(*scale, *pose));
          orbit = orbit_camera_for(*scale, *pose);
        }
        ghost.reset();
        if (panel.ghost && playback.mode() != SampleMode::raw)
          ghost = source.poses(choice->clip.name, SampleMode::raw, times).at(0);
        // The window shows the state; stderr gets only the transitions (for logs and tests).
        if (!error.empty() || !announced)
          std::fprintf(stderr, "mocap-view: %s, clip \"%s\" (%s)\n", source.describe().c_str(),
                       choice->clip.name.c_str(), sample_mode_name(playback.mode()));
        announced = true;
        error.clear();
      } catch (const std::exception& failure) {
        if (error != failure.what()) std::fprintf(stderr, "mocap-view: %s\n", failure.what());
        error = failure.what();
        retry_at = now + kRetrySeconds;
        choice.reset();  // the server may have restarted with other clips
      }
    }

    int fb_width = 0;
    int fb_height = 0;
    glfwGetFramebufferSize(handle, &fb_width, &fb_height);
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();

    // Orbit controls, unless the panel has the mouse.
    double cursor_x = 0.0;
    double cursor_y = 0.0;
    glfwGetCursorPos(handle, &cursor_x, &cursor_y);
    const double dx = cursor_x - last_cursor_x;
    const double dy = cursor_y - last_cursor_y;
    last_cursor_x = cursor_x;
    last_cursor_y = cursor_y;
    if (orbit && panel.camera == CameraKind::orbit && !ImGui::GetIO().WantCaptureMouse) {
      if (glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) orbit->rotate(dx, dy);
      if (glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
          glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS)
        orbit->pan(dx, dy, fb_height, lens);
      if (mouse.scroll != 0.0) orbit->dolly(std::pow(0.9, mouse.scroll));
    }
    mouse.scroll = 0.0;

    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fb_width, fb_height);
    if (pose && scale && fb_width > 0 && fb_height > 0) {
      if (panel.reset_camera) {
        orbit = orbit_camera_for(*scale, *pose);
        tracking = TrackingCamera(tracking.settings());
        panel.reset_camera = false;
      }
      double heading = tracking.initialised() ? tracking.smoothed_heading() : 0.0;
      heading = heading_of(pose->rotations.at(0), heading);
      tracking.update(pose->origins.at(0), heading, dt);
      const CameraPose camera_pose =
          panel.camera == CameraKind::track ? tracking.pose() : orbit->pose();
      renderer.render(glm::mat4(view_matrix(camera_pose)),
                      glm::mat4(projection_matrix(lens, static_cast<double>(fb_width) / fb_height)),
                      glm::vec3(camera_pose.eye), *scale, glm::vec3(camera_pose.target), *pose,
                      ghost ? &*ghost : nullptr);
    } else {
      glClearColor(kBackgroundColour.r, kBackgroundColour.g, kBackgroundColour.b, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    }

    std::string status = source.describe();
    if (!error.empty()) status += " (retrying)";
    draw_playback_panel(playback, panel, status, error);
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    glfwSwapBuffers(handle);
  }
  return 0;
}

}  // namespace mocap::viewer
