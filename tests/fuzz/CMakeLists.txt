# libFuzzer targets for the ASF/AMC/BVH readers, the protocol codec and mocapd sessions (clang only;
# see the `fuzz` preset and scripts/fuzz.sh, which also builds a seed corpus and runs them).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOCAP_BUILD_FUZZERS needs clang++ (use the `fuzz` preset)")
endif()

# This is the only clang build. Two clang-only warnings flag code g++ -Werror (the project's
# compiler, which enforces the warning set) accepts: aggregate initialisers that leave trailing
# members to their default constructors, and private members clang sees as unused. They must
# not stop the fuzzers from building.
target_compile_options(mocap_build_flags INTERFACE -Wno-missing-field-initializers
                                                   -Wno-unused-private-field)

set(MOCAP_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                     -fno-omit-frame-pointer)
# The parsers live in mocap_motion: instrument it for coverage and the sanitizers as well.
foreach(_motion_part mocap_motion_runtime mocap_motion)
  target_compile_options(${_motion_part} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                                 -fno-sanitize-recover=all -fno-omit-frame-pointer)
endforeach()

foreach(format asf amc bvh)
  mocap_add_executable(mocap_fuzz_${format} fuzz_${format}.cpp)
  target_link_libraries(mocap_fuzz_${format} PRIVATE mocap::motion)
  target_compile_options(mocap_fuzz_${format} PRIVATE ${MOCAP_FUZZ_FLAGS})
  target_link_options(mocap_fuzz_${format} PRIVATE ${MOCAP_FUZZ_FLAGS})
endforeach()
# The AMC fuzzer parses against the skeleton that scripts/fuzz.sh also seeds the ASF fuzzer with.
target_compile_definitions(mocap_fuzz_amc
                           PRIVATE MOCAP_FUZZ_SKELETON_ASF="${CMAKE_CURRENT_SOURCE_DIR}/seeds/skeleton.asf")

# ---- mocap::protocol (owned by the protocol library; keep this block separate) ----
if(TARGET mocap::protocol)
  target_compile_options(mocap_protocol PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                                -fno-sanitize-recover=all -fno-omit-frame-pointer)
  mocap_add_executable(mocap_fuzz_protocol fuzz_protocol.cpp)
  target_link_libraries(mocap_fuzz_protocol PRIVATE mocap::protocol)
  target_compile_options(mocap_fuzz_protocol PRIVATE ${MOCAP_FUZZ_FLAGS})
  target_link_options(mocap_fuzz_protocol PRIVATE ${MOCAP_FUZZ_FLAGS})
endif()

# ---- mocapd sessions: a real in-process Server (mocapd_core) driven over its Unix socket and
# its tls:// listener (the harness makes the certificate with OpenSSL and speaks TLS through
# mocap::net's client; mocapd_core links both publicly) ----
if(TARGET mocapd_core)
  target_compile_options(mocapd_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                             -fno-sanitize-recover=all -fno-omit-frame-pointer)
  mocap_add_executable(mocap_fuzz_session fuzz_session.cpp)
  target_link_libraries(mocap_fuzz_session PRIVATE mocapd_core)
  target_compile_options(mocap_fuzz_session PRIVATE ${MOCAP_FUZZ_FLAGS})
  target_link_options(mocap_fuzz_session PRIVATE ${MOCAP_FUZZ_FLAGS})
endif()
