# mocapd: the pose server daemon. Everything but main() is a library so tests can reach the
# config parser and pose service directly.
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Threads REQUIRED)
# TLS listeners (tls_context.hpp, session_stream.hpp): Asio's SSL support on Debian's OpenSSL 3.
find_package(OpenSSL 3 REQUIRED)

add_library(mocapd_core STATIC
            access_config.cpp
            access_control.cpp
            authorization.cpp
            clip_messages.cpp
            clip_store.cpp
            config.cpp
            config_fields.cpp
            config_library.cpp
            dds_config.cpp
            listener.cpp
            osc_config.cpp
            pose_service.cpp
            rig_backend.cpp
            rig_command_log.cpp
            rig_driver.cpp
            rig_playback.cpp
            rig_stats.cpp
            server.cpp
            server_stats.cpp
            service_log.cpp
            service_notifier.cpp
            session.cpp
            stats_reply.cpp
            stream_engine.cpp
            stream_output.cpp
            subscription.cpp
            timed_output.cpp
            tls_context.cpp)
add_library(mocap::daemon_core ALIAS mocapd_core)
target_include_directories(mocapd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Standalone Asio (libasio-dev) is header-only and ships no CMake package.
target_compile_definitions(mocapd_core PUBLIC ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(mocapd_core
                      PUBLIC mocap::motion mocap::protocol mocap::net spdlog::spdlog fmt::fmt
                             tomlplusplus::tomlplusplus Threads::Threads OpenSSL::SSL
                             OpenSSL::Crypto
                      PRIVATE mocap::build_flags mocap::rig mocap::xmltext)

# sd_notify for Type=notify units (service_notifier.hpp): on by default when libsystemd-dev is
# installed; without it mocapd still runs under systemd as Type=simple.
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(LIBSYSTEMD IMPORTED_TARGET libsystemd)
endif()
option(MOCAP_SYSTEMD "Notify systemd (sd_notify: ready, status, reload, watchdog)"
       ${LIBSYSTEMD_FOUND})
if(MOCAP_SYSTEMD)
  if(NOT LIBSYSTEMD_FOUND)
    message(FATAL_ERROR "MOCAP_SYSTEMD needs libsystemd (Debian: libsystemd-dev, see "
                        "scripts/install-deps.sh), or configure with -DMOCAP_SYSTEMD=OFF")
  endif()
  target_link_libraries(mocapd_core PRIVATE PkgConfig::LIBSYSTEMD)
  target_compile_definitions(mocapd_core PRIVATE MOCAP_HAVE_SYSTEMD=1)
endif()

# OSC output ([[osc]] blocks, osc_publisher.hpp): on by default when liblo-dev is installed;
# without it an [[osc]] block is a config error naming the missing option.
if(PkgConfig_FOUND)
  pkg_check_modules(LIBLO IMPORTED_TARGET liblo)
endif()
option(MOCAP_WITH_OSC "OSC output of poses ([[osc]] config blocks) through liblo" ${LIBLO_FOUND})
if(MOCAP_WITH_OSC)
  if(NOT LIBLO_FOUND)
    message(FATAL_ERROR "MOCAP_WITH_OSC needs liblo (Debian: liblo-dev, see "
                        "scripts/install-deps.sh), or configure with -DMOCAP_WITH_OSC=OFF")
  endif()
  target_sources(mocapd_core PRIVATE osc_publisher.cpp)
  target_link_libraries(mocapd_core PRIVATE PkgConfig::LIBLO)
  target_compile_definitions(mocapd_core PRIVATE MOCAP_HAVE_OSC=1)
endif()

# DDS output for ROS 2 ([[dds]] blocks, dds_publisher.hpp): on by default when Cyclone DDS
# (cyclonedds-dev, with idlc from cyclonedds-tools) is installed; without it a [[dds]] block is a
# config error naming the missing option. The ROS 2 message types are generated from
# dds/idl/*.idl by idlc at build time.
find_package(CycloneDDS QUIET)
option(MOCAP_WITH_DDS "DDS output of poses for ROS 2 ([[dds]] config blocks) through Cyclone DDS"
       ${CycloneDDS_FOUND})
if(MOCAP_WITH_DDS)
  if(NOT CycloneDDS_FOUND)
    message(FATAL_ERROR "MOCAP_WITH_DDS needs Cyclone DDS (Debian: cyclonedds-dev and "
                        "cyclonedds-tools, see scripts/install-deps.sh), or configure with "
                        "-DMOCAP_WITH_DDS=OFF")
  endif()
  enable_language(C)  # idlc writes C
  set(_ros_idl_dir ${CMAKE_CURRENT_SOURCE_DIR}/dds/idl)
  idlc_generate(TARGET mocap_ros_types
                FILES ${_ros_idl_dir}/builtin_interfaces.idl ${_ros_idl_dir}/std_msgs.idl
                      ${_ros_idl_dir}/sensor_msgs.idl ${_ros_idl_dir}/geometry_msgs.idl
                      ${_ros_idl_dir}/tf2_msgs.idl
                INCLUDES ${_ros_idl_dir}
                DEFAULT_EXTENSIBILITY final)
  # The generated code compiled once, without the project's warning flags (it is not ours).
  add_library(mocap_ros_msgs STATIC)
  # The sources PRIVATE (C is enabled in this directory only), the headers for every user.
  target_link_libraries(mocap_ros_msgs PRIVATE mocap_ros_types PUBLIC CycloneDDS::ddsc)
  get_target_property(_ros_msgs_include mocap_ros_types INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(mocap_ros_msgs PUBLIC ${_ros_msgs_include})
  target_compile_options(mocap_ros_msgs PRIVATE -w)  # also the C++-only options given to all
  target_sources(mocapd_core PRIVATE dds_publisher.cpp)
  target_link_libraries(mocapd_core PRIVATE mocap_ros_msgs)
  target_compile_definitions(mocapd_core PRIVATE MOCAP_HAVE_DDS=1)
endif()

mocap_add_executable(mocapd main.cpp)
target_link_libraries(mocapd PRIVATE mocapd_core mocap::version CLI11::CLI11)
