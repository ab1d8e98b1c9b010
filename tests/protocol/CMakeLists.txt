# mocap::protocol: encoding, frame parsing, field validation and the shared test vectors.
find_package(nlohmann_json REQUIRED)
mocap_add_gtest(mocap_protocol_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::protocol
                mocap::protocol_json)
target_compile_definitions(mocap_protocol_tests PRIVATE
                           MOCAP_PROTOCOL_VECTORS_DIR="${PROJECT_SOURCE_DIR}/protocol/vectors")
