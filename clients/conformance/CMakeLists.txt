# mocap-conformance: protocol conformance suite, run against any server of protocol/SPEC.md.
# It speaks through raw sockets (connected by mocap::net) and mocap::protocol (mocap::client only
# for address parsing) and checks poses with its own forward kinematics, never with mocap::motion.
find_package(glm REQUIRED)
find_package(Threads REQUIRED)
mocap_add_executable(mocap-conformance
                     cases_framing.cpp
                     cases_hardening.cpp
                     cases_loop_time.cpp
                     cases_pose_consistency.cpp
                     cases_query.cpp
                     cases_request_errors.cpp
                     cases_rig.cpp
                     cases_roles.cpp
                     cases_stream.cpp
                     connection.cpp
                     forward_kinematics.cpp
                     junit_report.cpp
                     main.cpp
                     suite.cpp)
target_link_libraries(mocap-conformance PRIVATE mocap::client mocap::net mocap::protocol mocap::version
                                                mocap::xmltext
                                                glm::glm Threads::Threads)
