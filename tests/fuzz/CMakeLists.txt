# libFuzzer targets for the ASF/AMC readers (clang only; see the `fuzz` preset and
# scripts/fuzz.sh, which also builds a seed corpus and runs them).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOCAP_BUILD_FUZZERS needs clang++ (use the `fuzz` preset)")
endif()

set(MOCAP_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                     -fno-omit-frame-pointer)
# The parsers live in mocap_motion: instrument it for coverage and the sanitizers as well.
target_compile_options(mocap_motion PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                            -fno-sanitize-recover=all -fno-omit-frame-pointer)

foreach(format asf amc)
  mocap_add_executable(mocap_fuzz_${format} fuzz_${format}.cpp)
  target_link_libraries(mocap_fuzz_${format} PRIVATE mocap::motion)
  target_compile_options(mocap_fuzz_${format} PRIVATE ${MOCAP_FUZZ_FLAGS})
  target_link_options(mocap_fuzz_${format} PRIVATE ${MOCAP_FUZZ_FLAGS})
endforeach()

# ---- mocap::protocol (owned by the protocol library; keep this block separate) ----
if(TARGET mocap::protocol)
  target_compile_options(mocap_protocol PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                                -fno-sanitize-recover=all -fno-omit-frame-pointer)
  mocap_add_executable(mocap_fuzz_protocol fuzz_protocol.cpp)
  target_link_libraries(mocap_fuzz_protocol PRIVATE mocap::protocol)
  target_compile_options(mocap_fuzz_protocol PRIVATE ${MOCAP_FUZZ_FLAGS})
  target_link_options(mocap_fuzz_protocol PRIVATE ${MOCAP_FUZZ_FLAGS})
endif()
