# mocap::xmltext: XML escaping shared by every XML writer (mocap urdf, mocap-conformance's JUnit
# report, mocapd's Cyclone DDS configuration). Depends on nothing.
add_library(mocap_xmltext STATIC src/xml_text.cpp)
add_library(mocap::xmltext ALIAS mocap_xmltext)
target_include_directories(mocap_xmltext PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mocap_xmltext PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
