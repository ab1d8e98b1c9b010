# Test tree mirrors the source tree. Each directory builds one GoogleTest binary.
add_library(mocap_test_support INTERFACE)
target_include_directories(mocap_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(mocap_test_support INTERFACE
                           MOCAP_SHARED_DATA_DIR="${MOCAP_SHARED_DATA_DIR}")

# mocap_add_gtest(NAME DIR LIBS...): every test_*.cpp in DIR becomes one binary NAME.
function(mocap_add_gtest name dir)
  file(GLOB _sources CONFIGURE_DEPENDS ${dir}/test_*.cpp)
  mocap_add_executable(${name} ${_sources})
  target_link_libraries(${name} PRIVATE ${ARGN} mocap_test_support GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

# Programs the tests run (rig device simulator and driver, protocol vector generator and the
# JSON form of messages); not part of any library.
add_subdirectory(tools)

add_subdirectory(common/jsontext)
add_subdirectory(common/xmltext)
add_subdirectory(common/net)
add_subdirectory(common/version)
add_subdirectory(motion)
add_subdirectory(protocol)
add_subdirectory(rig)
add_subdirectory(cli)
add_subdirectory(server)
add_subdirectory(service)
add_subdirectory(clients)
add_subdirectory(conformance)
add_subdirectory(viewer)
add_subdirectory(vm)
add_subdirectory(packaging)
# ROS 2 interop of mocapd's DDS output, checked with a Fast DDS subscriber (built only when Fast
# DDS is installed).
add_subdirectory(dds)
if(MOCAP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(MOCAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
