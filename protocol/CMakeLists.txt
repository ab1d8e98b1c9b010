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

# The JSON form of messages and the generator of protocol/vectors/ are test tools:
# tests/tools/protocol.
