# mocapctl: command-line client of a running mocapd (list, skeleton, query, stream, time, ...).
find_package(CLI11 REQUIRED)
file(GLOB MOCAPCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# `stream --osc` (osc_forward.hpp) with the daemon's OSC option: liblo, found again here because
# pkg-config's imported target belongs to the folder that made it.
if(NOT MOCAP_WITH_OSC)
  list(FILTER MOCAPCTL_SOURCES EXCLUDE REGEX "osc_forward\\.cpp$")
endif()
mocap_add_executable(mocapctl ${MOCAPCTL_SOURCES})
target_link_libraries(mocapctl PRIVATE mocap::client mocap::jsontext mocap::net mocap::version
                                       mocap::subcommand mocap::subcommand_tls)
target_link_libraries(mocapctl PRIVATE mocap::motion)  # `export` (clip_export.hpp)
if(MOCAP_WITH_OSC)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
  target_link_libraries(mocapctl PRIVATE PkgConfig::LIBLO)
  target_compile_definitions(mocapctl PRIVATE MOCAP_HAVE_OSC=1)
endif()
