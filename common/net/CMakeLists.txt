# mocap::net: endpoint text ("HOST:PORT", "[IPV6]:PORT", "unix:/PATH") and the resolve + connect
# loop, defined once. mocapd parses its listen addresses with it; the C++ client library,
# mocapctl and mocap-conformance parse server addresses and connect with it. Depends on nothing
# but POSIX and, for the client side of TLS (mocap/net/tls_client.hpp), OpenSSL, so the daemon
# can use it without linking the client library.
find_package(OpenSSL 3 REQUIRED)
add_library(mocap_net STATIC src/endpoint.cpp src/connect.cpp src/tls_client.cpp)
add_library(mocap::net ALIAS mocap_net)
target_include_directories(mocap_net PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mocap_net PRIVATE $<BUILD_INTERFACE:mocap::build_flags> OpenSSL::SSL
                                        OpenSSL::Crypto)
