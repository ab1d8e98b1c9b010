# Pose-server load tools and baselines (scripts/bench-server.sh runs them; not run in CI).
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_library(mocap_bench_net STATIC net_common.cpp)
target_include_directories(mocap_bench_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mocap_bench_net PUBLIC mocap::protocol PRIVATE mocap::build_flags mocap::net)

# Minimal epoll / Asio / blocking servers answering framed requests with canned replies.
mocap_add_executable(mocap-bench-baseline baseline_server.cpp)
target_compile_definitions(mocap-bench-baseline PRIVATE ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(mocap-bench-baseline PRIVATE mocap_bench_net CLI11::CLI11 Threads::Threads)

# Closed-loop QUERY load (throughput, round-trip latency) from one epoll thread.
mocap_add_executable(mocap-bench-rr rr_client.cpp)
target_link_libraries(mocap-bench-rr PRIVATE mocap_bench_net CLI11::CLI11)

# Many subscribers read by one epoll thread: jitter and drops (--baseline: against a bare
# canned-frame server in the tool, the same-run baseline).
mocap_add_executable(mocap-bench-stream stream_load.cpp stream_baseline.cpp)
target_link_libraries(mocap-bench-stream PRIVATE mocap_bench_net CLI11::CLI11)

# Random valid and invalid requests from many clients while sampling mocapd's RSS.
mocap_add_executable(mocap-bench-soak soak.cpp)
target_link_libraries(mocap-bench-soak PRIVATE mocap_bench_net CLI11::CLI11)

# One busy clock-reading thread per CPU: how often and how long the host stops running a vCPU
# (context for the 1 kHz streaming figures).
mocap_add_executable(mocap-bench-host-stalls host_stalls.cpp)
target_link_libraries(mocap-bench-host-stalls PRIVATE mocap_bench_net CLI11::CLI11 Threads::Threads)
