# mocap::protocol: the pose server's wire protocol (protocol/SPEC.md). Encoding, decoding and
# an incremental frame parser; no I/O and no dependency on server/ (a leaf with its own root).
add_library(mocap_protocol STATIC
            src/codec_io.cpp
            src/decode.cpp
            src/encode.cpp
            src/frame_parser.cpp
            src/messages.cpp
            src/pose_codec.cpp
            src/wire.cpp)
add_library(mocap::protocol ALIAS mocap_protocol)
target_include_directories(mocap_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mocap_protocol PRIVATE mocap::build_flags)

# JSON form of messages (for protocol/vectors/ and tests) and the vector generator. Optional:
# only nlohmann_json (a test/tool dependency) is needed.
find_package(nlohmann_json QUIET)
if(nlohmann_json_FOUND)
  add_library(mocap_protocol_json STATIC tools/message_json.cpp tools/sample_messages.cpp
                                      tools/vectors.cpp)
  add_library(mocap::protocol_json ALIAS mocap_protocol_json)
  target_include_directories(mocap_protocol_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
  target_link_libraries(mocap_protocol_json PUBLIC mocap::protocol nlohmann_json::nlohmann_json
                                            PRIVATE mocap::build_flags)

  mocap_add_executable(mocap_protocol_vectors tools/make_vectors.cpp)
  target_link_libraries(mocap_protocol_vectors PRIVATE mocap::protocol_json)
endif()
