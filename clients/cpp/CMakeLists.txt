# mocap::client: blocking POSIX-socket client of the pose protocol (docs/clients.md).
find_package(Threads REQUIRED)
add_library(mocap_client STATIC
            src/client.cpp
            src/clock_sync.cpp
            src/endpoint.cpp
            src/errors.cpp
            src/frame_channel.cpp
            src/socket.cpp)
add_library(mocap::client ALIAS mocap_client)
target_include_directories(mocap_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocap_client PUBLIC mocap::protocol Threads::Threads
                                   PRIVATE mocap::build_flags)
