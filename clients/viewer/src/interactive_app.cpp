#include "interactive_app.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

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
#include "scene_session.hpp"
#include "text_overlay.hpp"

namespace mocap::viewer {

namespace {

constexpr double kRetrySeconds = 1.0;

struct MouseState {
  double scroll = 0.0;  // accumulated wheel steps since the last frame
  double last_cursor_x = 0.0;
  double last_cursor_y = 0.0;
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

// What the frame loop carries from one frame to the next.
struct ViewerState {
  Playback playback;
  PanelState panel;
  std::optional<SceneSession> session;
  std::optional<FrameScene> frame;
  bool cameras_ready = false;
  std::optional<OrbitCamera> orbit;
  TrackingCamera tracking;
  std::string error;
  bool announced = false;
  double retry_at = 0.0;
};

// Picks the clip and mode on (re)connecting and sets playback to it.
void choose_and_start_clip(PoseSource& source, const ViewerOptions& options, ViewerState& state) {
  state.session.emplace(source, options);
  const ClipChoice& choice = state.session->main().choice;
  // After a reconnect to the same clip, carry on at the same time (the mode is chosen
  // afresh: the restarted server may not offer the previous one).
  const bool same_clip = state.playback.clip().name == choice.clip.name;
  const double resume_time = same_clip ? state.playback.time() : options.time;
  state.playback.set_clip(choice.clip, choice.mode);
  state.playback.seek(resume_time);
  if (!same_clip) state.cameras_ready = false;
}

// Advances playback by dt and fetches everything the frame shows at the new time.
void sample_current_pose(ViewerState& state, double dt) {
  SceneSession& session = *state.session;
  state.playback.advance(dt);
  session.set_trail_seconds(state.panel.trails ? state.panel.trail_seconds : 0.0);
  state.frame = session.sample(state.playback.time(), state.playback.mode(), state.panel.ghost);
  if (!state.cameras_ready) {
    PoseFrame framed = session.first_pose();
    for (glm::dvec3& origin : framed.origins) origin += session.camera_shift();
    state.tracking = TrackingCamera(tracking_settings_for(session.scale(), framed));
    state.orbit = orbit_camera_for(session.scale(), framed);
    state.cameras_ready = true;
  }
}

// Server work: connect (or reconnect) and sample. Failures are shown and retried.
void update_from_server(PoseSource& source, const ViewerOptions& options, ViewerState& state,
                        double now, double dt) {
  if (now < state.retry_at) return;
  try {
    if (!state.session) choose_and_start_clip(source, options, state);
    sample_current_pose(state, dt);
    // The window shows the state; stderr gets only the transitions (for logs and tests).
    if (!state.error.empty() || !state.announced)
      std::fprintf(stderr, "mocap-view: %s, clip \"%s\" (%s)\n", source.describe().c_str(),
                   state.session->main().choice.clip.name.c_str(),
                   sample_mode_name(state.playback.mode()));
    state.announced = true;
    state.error.clear();
  } catch (const std::exception& failure) {
    if (state.error != failure.what()) std::fprintf(stderr, "mocap-view: %s\n", failure.what());
    state.error = failure.what();
    state.retry_at = now + kRetrySeconds;
    state.session.reset();  // the server may have restarted with other clips
  }
}

// Orbit controls, unless the panel has the mouse.
void apply_orbit_controls(GLFWwindow* handle, MouseState& mouse, ViewerState& state, int fb_height,
                          const Lens& lens) {
  double cursor_x = 0.0;
  double cursor_y = 0.0;
  glfwGetCursorPos(handle, &cursor_x, &cursor_y);
  const double dx = cursor_x - mouse.last_cursor_x;
  const double dy = cursor_y - mouse.last_cursor_y;
  mouse.last_cursor_x = cursor_x;
  mouse.last_cursor_y = cursor_y;
  if (state.orbit && state.panel.camera == CameraKind::orbit && !ImGui::GetIO().WantCaptureMouse) {
    if (glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS)
      state.orbit->rotate(dx, dy);
    if (glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
        glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS)
      state.orbit->pan(dx, dy, fb_height, lens);
    if (mouse.scroll != 0.0) state.orbit->dolly(std::pow(0.9, mouse.scroll));
  }
  mouse.scroll = 0.0;
}

// Draws the frame from the chosen camera, or just the background before there is one.
// Returns the view-projection used (for the text overlay), if anything was drawn.
std::optional<glm::dmat4> draw_scene(SceneRenderer& renderer, ViewerState& state, const Lens& lens,
                                     int fb_width, int fb_height, double dt) {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fb_width, fb_height);
  if (!(state.frame && state.session && state.cameras_ready && fb_width > 0 && fb_height > 0)) {
    glClearColor(kBackgroundColour.r, kBackgroundColour.g, kBackgroundColour.b, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    return std::nullopt;
  }
  const SceneSession& session = *state.session;
  const PoseFrame& pose = state.frame->pose;
  if (state.panel.reset_camera) {
    PoseFrame framed = pose;
    for (glm::dvec3& origin : framed.origins) origin += session.camera_shift();
    state.orbit = orbit_camera_for(session.scale(), framed);
    state.tracking = TrackingCamera(state.tracking.settings());
    state.panel.reset_camera = false;
  }
  double heading = state.tracking.initialised() ? state.tracking.smoothed_heading() : 0.0;
  heading = heading_of(pose.rotations.at(0), heading);
  state.tracking.update(pose.origins.at(0) + session.camera_shift(), heading, dt);
  const CameraPose camera_pose =
      state.panel.camera == CameraKind::track ? state.tracking.pose() : state.orbit->pose();
  const glm::dmat4 view = view_matrix(camera_pose);
  const glm::dmat4 projection = projection_matrix(lens, static_cast<double>(fb_width) / fb_height);
  renderer.render(glm::mat4(view), glm::mat4(projection), glm::vec3(camera_pose.eye),
                  session.scale(), glm::vec3(camera_pose.target), session.contents(*state.frame));
  return projection * view;
}

// HUD and bone names behind the panels, in window coordinates.
void draw_text_overlay(const ViewerState& state, const std::optional<glm::dmat4>& view_projection,
                       int fb_width, int fb_height) {
  if (!state.frame || !state.session || !view_projection) return;
  ImDrawList& draw_list = *ImGui::GetBackgroundDrawList();
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  if (state.panel.bone_names) {
    std::vector<TextLabel> labels = bone_name_labels(
        state.frame->pose, state.session->main().skeleton, *view_projection, fb_width, fb_height);
    // Framebuffer pixels to window coordinates (they differ on high-DPI displays).
    const float sx = fb_width > 0 ? display.x / static_cast<float>(fb_width) : 1.0f;
    const float sy = fb_height > 0 ? display.y / static_cast<float>(fb_height) : 1.0f;
    for (TextLabel& label : labels) label.pixel *= glm::vec2(sx, sy);
    draw_labels(draw_list, labels);
  }
  if (state.panel.hud) draw_hud(draw_list, hud_lines(state.frame->hud), display);
}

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

  ViewerState state;
  state.panel.camera = options.camera;
  state.panel.ghost = options.ghost;
  state.panel.hud = options.hud;
  state.panel.bone_names = options.bone_names;
  state.panel.trails = options.trails_s > 0.0;
  if (options.trails_s > 0.0) state.panel.trail_seconds = static_cast<float>(options.trails_s);
  double last_time = glfwGetTime();
  glfwGetCursorPos(handle, &mouse.last_cursor_x, &mouse.last_cursor_y);
  const Lens lens;

  while (!glfwWindowShouldClose(handle)) {
    glfwPollEvents();
    const double now = glfwGetTime();
    const double dt = now - last_time;
    last_time = now;
    update_from_server(source, options, state, now, dt);

    int fb_width = 0;
    int fb_height = 0;
    glfwGetFramebufferSize(handle, &fb_width, &fb_height);
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    apply_orbit_controls(handle, mouse, state, fb_height, lens);
    apply_playback_keys(state.playback, state.panel);
    const std::optional<glm::dmat4> view_projection =
        draw_scene(renderer, state, lens, fb_width, fb_height, dt);
    draw_text_overlay(state, view_projection, fb_width, fb_height);

    std::string status = source.describe();
    if (!state.error.empty()) status += " (retrying)";
    draw_playback_panel(state.playback, state.panel, status, state.error);
    if (state.session)
      draw_timeline(state.playback, state.frame ? state.frame->hud.source_frame : std::nullopt);
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    glfwSwapBuffers(handle);
  }
  return 0;
}

}  // namespace mocap::viewer
