# mocapd: the pose server daemon. Everything but main() is a library so tests can reach the
# config parser and pose service directly.
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Threads REQUIRED)

add_library(mocapd_core STATIC
            clip_messages.cpp
            clip_store.cpp
            config.cpp
            listener.cpp
            pose_service.cpp
            rig_backend.cpp
            rig_driver.cpp
            rig_playback.cpp
            rig_stats.cpp
            server.cpp
            server_stats.cpp
            session.cpp
            stream_engine.cpp
            stream_output.cpp
            subscription.cpp)
add_library(mocap::daemon_core ALIAS mocapd_core)
target_include_directories(mocapd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Standalone Asio (libasio-dev) is header-only and ships no CMake package.
target_compile_definitions(mocapd_core PUBLIC ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(mocapd_core
                      PUBLIC mocap::motion mocap::protocol spdlog::spdlog fmt::fmt
                             tomlplusplus::tomlplusplus Threads::Threads
                      PRIVATE mocap::build_flags mocap::rig)

mocap_add_executable(mocapd main.cpp)
target_link_libraries(mocapd PRIVATE mocapd_core CLI11::CLI11)
