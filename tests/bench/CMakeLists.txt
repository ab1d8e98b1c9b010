# Benchmarks (Google Benchmark)
if(NOT TARGET benchmark::benchmark)
  find_package(benchmark REQUIRED)
endif()

# World-pose evaluation: naive Euler/matrix evaluator vs RawSampleJob + LocalToWorldJob.
mocap_add_executable(mocap_bench_eval bench_eval.cpp)
target_link_libraries(mocap_bench_eval PRIVATE mocap::motion mocap_test_support benchmark::benchmark)

# ASF/AMC parse and write throughput (MB/s) on the largest shared clip vs a plain file read.
mocap_add_executable(mocap_bench_parse bench_parse.cpp)
target_link_libraries(mocap_bench_parse PRIVATE mocap::motion mocap_test_support benchmark::benchmark)

# Spline fitting (2180 frames x 62 channels to tolerance) and evaluation cost per value.
mocap_add_executable(mocap_bench_spline bench_spline.cpp)
target_link_libraries(mocap_bench_spline PRIVATE mocap::motion mocap_test_support benchmark::benchmark)

# Fitted clips: fit time (lambada, tolerance 0.01), bytes vs raw and ACL (tolerance 0.0045),
# fitted vs raw world-pose evaluation at random times.
mocap_add_executable(mocap_bench_fit bench_fit.cpp)
target_link_libraries(mocap_bench_fit PRIVATE mocap::motion mocap_test_support benchmark::benchmark)

# Pose server: load tools and baseline servers for scripts/bench-server.sh.
add_subdirectory(server)

# Safety envelope cost per actuator per tick (12 actuators) vs a bare clamp in the same run.
mocap_add_executable(mocap_bench_rig bench_rig.cpp)
target_link_libraries(mocap_bench_rig PRIVATE mocap::rig benchmark::benchmark)

# Rig tick loop timing at 1 kHz (12 actuators) against a bare timer loop in the same run; on
# the host (sim backend) and in the VM (SocketCAN on vcan, HID over uhid). See PERFORMANCE.md.
mocap_add_executable(mocap-bench-rig-timing bench_rig_timing.cpp
                     ${PROJECT_SOURCE_DIR}/tests/tools/rig/sine_trajectory.cpp)
target_include_directories(mocap-bench-rig-timing PRIVATE ${PROJECT_SOURCE_DIR}/tests/tools/rig)
target_compile_definitions(mocap-bench-rig-timing PRIVATE MOCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(mocap-bench-rig-timing PRIVATE mocap::rig benchmark::benchmark)
