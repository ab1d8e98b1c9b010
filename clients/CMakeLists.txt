# Protocol clients: the C++ library (mocap::client), `mocapctl` and the `mocap-view` viewer. They link only
# mocap::protocol. The Python client (clients/python) needs no build; tests/clients runs it.
add_subdirectory(cpp)
add_subdirectory(cli)
add_subdirectory(viewer)
