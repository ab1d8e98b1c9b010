# mocap::protocol_json: the JSON form of messages (protocol/vectors/ and the protocol tests), and
# mocap_protocol_vectors, which regenerates protocol/vectors/ (protocol/SPEC.md section 8).
find_package(nlohmann_json REQUIRED)
add_library(mocap_protocol_json STATIC message_json.cpp sample_messages.cpp vectors.cpp)
add_library(mocap::protocol_json ALIAS mocap_protocol_json)
target_include_directories(mocap_protocol_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mocap_protocol_json PUBLIC mocap::protocol nlohmann_json::nlohmann_json
                                          PRIVATE mocap::build_flags)

mocap_add_executable(mocap_protocol_vectors make_vectors.cpp)
target_link_libraries(mocap_protocol_vectors PRIVATE mocap::protocol_json)
