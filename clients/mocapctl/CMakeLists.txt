# mocapctl: command-line client of a running mocapd (list, skeleton, query, stream, time, ...).
find_package(CLI11 REQUIRED)
file(GLOB MOCAPCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
mocap_add_executable(mocapctl ${MOCAPCTL_SOURCES})
target_link_libraries(mocapctl PRIVATE mocap::client mocap::jsontext mocap::net mocap::version
                                       mocap::subcommand)
