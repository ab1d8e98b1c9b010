# mocap-view: camera math (no display) and screenshots of a live mocapd under Xvfb.
find_package(nlohmann_json REQUIRED)
find_package(PNG REQUIRED)

file(GLOB _viewer_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
mocap_add_executable(mocap_viewer_tests ${_viewer_test_sources})
target_link_libraries(mocap_viewer_tests PRIVATE mocap_viewer_core nlohmann_json::nlohmann_json
                                                 PNG::PNG GTest::gtest GTest::gtest_main)
# xvfb-run -a picks display numbers racily: never run two viewer tests at once.
gtest_discover_tests(mocap_viewer_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RESOURCE_LOCK xvfb)
target_link_libraries(mocap_viewer_tests PRIVATE mocap::client)
if(TARGET mocapd AND TARGET mocap-view)
  target_compile_definitions(mocap_viewer_tests PRIVATE MOCAP_MOCAPD_PATH="$<TARGET_FILE:mocapd>"
                                                        MOCAP_VIEW_PATH="$<TARGET_FILE:mocap-view>")
  add_dependencies(mocap_viewer_tests mocapd mocap-view)
endif()
# `mocap synth` writes the clips the contact and compare screenshots show.
if(TARGET mocap)
  target_compile_definitions(mocap_viewer_tests PRIVATE MOCAP_TOOL_PATH="$<TARGET_FILE:mocap>")
  add_dependencies(mocap_viewer_tests mocap)
endif()
