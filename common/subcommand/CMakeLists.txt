# mocap::subcommand: what the command-line programs (mocap, mocapctl) share about their
# subcommands: the registered-subcommand record and the error for bad user input. Header-only.
find_package(CLI11 REQUIRED)
add_library(mocap_subcommand INTERFACE)
add_library(mocap::subcommand ALIAS mocap_subcommand)
target_include_directories(mocap_subcommand
                           INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mocap_subcommand INTERFACE CLI11::CLI11)

# mocap::subcommand_tls: the TLS flags of the programs that connect (mocapctl, mocap-view) and
# their check (mocap/subcommand/tls_options.hpp). Its own target, so that mocap::subcommand keeps
# to CLI11 and `mocap` does not link mocap::net and OpenSSL. Header-only.
add_library(mocap_subcommand_tls INTERFACE)
add_library(mocap::subcommand_tls ALIAS mocap_subcommand_tls)
target_link_libraries(mocap_subcommand_tls INTERFACE mocap::subcommand mocap::net)
