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
# The same again as the installed shared library (packaging/), once this file has set it up.
cmake_language(DEFER CALL mocap_add_shared_twin mocap_client mocap_client_shared)
target_include_directories(mocap_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# mocap::net is public: mocap/client/endpoint.hpp names its Endpoint.
target_link_libraries(mocap_client PUBLIC mocap::protocol mocap::net Threads::Threads
                                   PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
