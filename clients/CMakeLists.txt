# Protocol clients: the C++ library (mocap::client), `mocapctl`, the `mocap-view` viewer and the
# `mocap-conformance` suite. They link only
# mocap::protocol. The Python client (clients/python) needs no build; tests/clients runs it.
add_subdirectory(cpp)
add_subdirectory(mocapctl)
add_subdirectory(viewer)
add_subdirectory(conformance)
