# mocap::motion: ASF/AMC, skeleton + FK, clips, spline fitting, cycles, evaluation.
# GLM (and Eigen, offline fitting only) are its only dependencies: no sockets, no threads.
file(GLOB MOCAP_MOTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mocap_motion STATIC ${MOCAP_MOTION_SOURCES})
add_library(mocap::motion ALIAS mocap_motion)
target_include_directories(mocap_motion PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mocap_motion PUBLIC glm::glm PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
target_compile_definitions(mocap_motion PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
# src/lanes.hpp hands 32-byte vectors between always-inlined functions; GCC's note on how they
# would be passed by value across a real call is moot there, and an error under -Werror (Clang
# warns the same way).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(mocap_motion PRIVATE -Wno-psabi)
endif()

# Eigen is used only inside the offline spline fitters (sparse LDL^T); never in public headers.
# Header-only, so the installed static library needs nothing of it: build tree only.
find_package(Eigen3 REQUIRED)
target_link_libraries(mocap_motion PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
