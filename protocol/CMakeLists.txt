# mocap::protocol: the pose server's wire protocol (protocol/SPEC.md). Encoding, decoding and
# an incremental frame parser; no I/O and no dependency on server/ (a leaf with its own root).
add_library(mocap_protocol STATIC
            src/codec_io.cpp
            src/decode.cpp
            src/encode.cpp
            src/frame_parser.cpp
            src/messages.cpp
            src/pose_codec.cpp
            src/text.cpp
            src/wire.cpp)
add_library(mocap::protocol ALIAS mocap_protocol)
# The same again as the installed shared library (packaging/), once this file has set it up.
cmake_language(DEFER CALL mocap_add_shared_twin mocap_protocol mocap_protocol_shared)
target_include_directories(mocap_protocol PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mocap_protocol PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)

# The JSON form of messages and the generator of protocol/vectors/ are test tools:
# tests/tools/protocol.
