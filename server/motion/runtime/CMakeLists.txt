file(GLOB MOCAP_MOTION_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mocap_motion_runtime STATIC ${MOCAP_MOTION_RUNTIME_SOURCES})
add_library(mocap::motion_runtime ALIAS mocap_motion_runtime)
target_include_directories(mocap_motion_runtime
                           PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mocap_motion_runtime PUBLIC glm::glm
                                           PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
target_compile_definitions(mocap_motion_runtime PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
# src/lanes.hpp hands 32-byte vectors between always-inlined functions; GCC's note on how they
# would be passed by value across a real call is moot there, and an error under -Werror (Clang
# warns the same way).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(mocap_motion_runtime PRIVATE -Wno-psabi)
endif()

# The runtime part stands alone: one source includes every runtime header (each must compile
# without offline/'s include folder), and the program links every object of the archive
# (whole archive) against nothing but GLM and the C++ library, so a runtime object that calls
# an offline function is an undefined reference here.
file(GLOB _runtime_headers CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/include/mocap/motion/*.hpp)
set(_check_source "// Generated: every runtime header of mocap::motion.\n")
foreach(_header IN LISTS _runtime_headers)
  get_filename_component(_name ${_header} NAME)
  string(APPEND _check_source "#include \"mocap/motion/${_name}\"\n")
endforeach()
string(APPEND _check_source "int main() { return 0; }\n")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/runtime_check.cpp CONTENT "${_check_source}")
mocap_add_executable(mocap_motion_runtime_check ${CMAKE_CURRENT_BINARY_DIR}/runtime_check.cpp)
target_link_libraries(mocap_motion_runtime_check
                      PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,mocap_motion_runtime>")
