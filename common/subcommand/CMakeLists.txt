# mocap::subcommand: what the command-line programs (mocap, mocapctl) share about their
# subcommands: the registered-subcommand record and the error for bad user input. Header-only.
find_package(CLI11 REQUIRED)
add_library(mocap_subcommand INTERFACE)
add_library(mocap::subcommand ALIAS mocap_subcommand)
target_include_directories(mocap_subcommand
                           INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mocap_subcommand INTERFACE CLI11::CLI11)
