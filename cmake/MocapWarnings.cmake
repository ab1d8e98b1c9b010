# Project-wide compiler flags, applied through an interface target so that only our own
# targets see them (third-party headers are included as SYSTEM by their imported targets).
add_library(mocap_build_flags INTERFACE)
add_library(mocap::build_flags ALIAS mocap_build_flags)

target_compile_options(mocap_build_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                   -Wnon-virtual-dtor -Wold-style-cast)
if(MOCAP_WERROR)
  target_compile_options(mocap_build_flags INTERFACE -Werror)
endif()

if(MOCAP_SANITIZE)
  string(REPLACE "," ";" _mocap_sanitizers "${MOCAP_SANITIZE}")
  foreach(_san IN LISTS _mocap_sanitizers)
    target_compile_options(mocap_build_flags INTERFACE -fsanitize=${_san})
    target_link_options(mocap_build_flags INTERFACE -fsanitize=${_san})
  endforeach()
  target_compile_options(mocap_build_flags INTERFACE -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=all)
  target_link_options(mocap_build_flags INTERFACE -fno-sanitize-recover=all)
endif()

# mocap_add_executable(NAME SOURCES...): a binary in <build>/bin with the project flags.
function(mocap_add_executable name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mocap::build_flags)
endfunction()
