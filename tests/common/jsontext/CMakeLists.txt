# mocap::jsontext: Python json.dumps spelling of doubles and strings.
mocap_add_gtest(mocap_jsontext_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::jsontext)
