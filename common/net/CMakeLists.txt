# mocap::net: endpoint text ("HOST:PORT", "[IPV6]:PORT", "unix:/PATH") and the resolve + connect
# loop, defined once. mocapd parses its listen addresses with it; the C++ client library,
# mocapctl and mocap-conformance parse server addresses and connect with it. Depends on nothing
# but POSIX, so the daemon can use it without linking the client library.
add_library(mocap_net STATIC src/endpoint.cpp src/connect.cpp)
add_library(mocap::net ALIAS mocap_net)
target_include_directories(mocap_net PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mocap_net PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
