file(GLOB MOCAP_MOTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mocap_motion STATIC ${MOCAP_MOTION_SOURCES})
add_library(mocap::motion ALIAS mocap_motion)
# The runtime part's private headers (channel poses, heading split, spline checks) serve the
# builders too.
target_include_directories(mocap_motion PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                ${CMAKE_CURRENT_SOURCE_DIR}/../runtime/src)
target_link_libraries(mocap_motion PUBLIC mocap_motion_runtime
                                   PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
# Exported CSV numbers (clip_export.hpp) in the spelling `mocap` and `mocapctl` print.
target_link_libraries(mocap_motion PRIVATE mocap::jsontext)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(mocap_motion PRIVATE -Wno-psabi)
endif()

# Eigen is used only inside the offline spline fitters (sparse LDL^T); never in public headers.
# Header-only, so the installed static library needs nothing of it: build tree only.
find_package(Eigen3 REQUIRED)
target_link_libraries(mocap_motion PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
