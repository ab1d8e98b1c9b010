# mocap-view: the OpenGL client of the pose protocol. It links only mocap::client (never
# mocap::motion): everything it draws comes over the socket.
find_package(glm REQUIRED)

# Camera math, playback clock, option parsing, body sides, loop sources, trails and HUD text:
# no GL and no network, so the unit tests need neither a display nor a server.
add_library(mocap_viewer_core STATIC
            src/body_parts.cpp
            src/camera_view.cpp
            src/clip_choice.cpp
            src/damped_spring.cpp
            src/hud_text.cpp
            src/loop_source.cpp
            src/motion_trails.cpp
            src/orbit_camera.cpp
            src/playback.cpp
            src/pose_source.cpp
            src/tracking_camera.cpp
            src/viewer_options.cpp)
target_include_directories(mocap_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mocap_viewer_core PUBLIC glm::glm PRIVATE mocap::build_flags)

find_package(glfw3 REQUIRED)
find_package(PNG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
# Debian's libimgui-dev: pkg-config "imgui", with the GLFW and OpenGL 3 backends inside
# libimgui.a and their headers under /usr/include/imgui/backends.
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

mocap_add_executable(mocap-view
                     src/camera_dump.cpp
                     src/client_pose_source.cpp
                     src/gl_mesh.cpp
                     src/gl_window.cpp
                     src/interactive_app.cpp
                     src/main.cpp
                     src/offscreen_target.cpp
                     src/playback_panel.cpp
                     src/png_writer.cpp
                     src/scene_framing.cpp
                     src/scene_renderer.cpp
                     src/scene_session.cpp
                     src/screenshot_mode.cpp
                     src/shader_program.cpp
                     src/text_overlay.cpp)
target_include_directories(mocap-view SYSTEM PRIVATE ${IMGUI_INCLUDEDIR}/backends)
target_link_libraries(mocap-view PRIVATE mocap_viewer_core mocap::client mocap::version
                                         mocap::subcommand_tls glfw
                                         PkgConfig::EPOXY PkgConfig::IMGUI PNG::PNG CLI11::CLI11
                                         ${CMAKE_DL_LIBS})

