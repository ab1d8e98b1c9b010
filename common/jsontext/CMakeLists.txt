# mocap::jsontext: JSON text spelled exactly like Python's json.dumps defaults (string escaping,
# shortest round-trip doubles). Depends on nothing, so both `mocap` (server side) and `mocapctl`
# (which may link only protocol and client code) share one spelling.
add_library(mocap_jsontext STATIC src/json_text.cpp)
add_library(mocap::jsontext ALIAS mocap_jsontext)
target_include_directories(mocap_jsontext PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mocap_jsontext PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
