# mocap: the offline tool (inspect, fk, sample, synth, play, ...).
find_package(CLI11 REQUIRED)
file(GLOB MOCAP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(MOCAP_CLI_SOURCES)
  mocap_add_executable(mocap ${MOCAP_CLI_SOURCES})
  target_link_libraries(mocap PRIVATE mocap::motion mocap::jsontext mocap::xmltext mocap::version mocap::subcommand)
endif()
