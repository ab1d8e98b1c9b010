# mocap::xmltext: XML escaping of anything, well-formed or not.
mocap_add_gtest(mocap_xmltext_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::xmltext)
