# mocap::net: the endpoint text every program shares and the clients' resolve + connect loop.
find_package(Threads REQUIRED)
mocap_add_gtest(mocap_net_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::net Threads::Threads)
