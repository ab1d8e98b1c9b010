# VM tests: boot Debian's kernel under QEMU (TCG, no KVM needed) with a busybox initramfs and
# run the SocketCAN programs on vcan there. Labelled `vm`; `ctest -L vm` runs only these,
# `ctest -LE vm` everything else. See docs/vm-tests.md.
if(NOT MOCAP_RIG_SOCKETCAN)
  return()
endif()
find_package(CLI11 REQUIRED)

mocap_add_executable(mocap-vm-candump-check candump_check.cpp)
target_link_libraries(mocap-vm-candump-check PRIVATE mocap::rig CLI11::CLI11)

set(MOCAP_VM_CACHE_DIR "${CMAKE_BINARY_DIR}/vm-cache"
    CACHE PATH "Where the VM harness keeps the downloaded kernel package between runs")

add_test(NAME vm.socketcan
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                 --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/socketcan.sh
                 --bin-dir ${CMAKE_BINARY_DIR}/bin
                 --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                 --extra-rig-dir ${CMAKE_CURRENT_SOURCE_DIR}/rigs
                 --cache-dir ${MOCAP_VM_CACHE_DIR}
                 --work-dir ${CMAKE_CURRENT_BINARY_DIR}/socketcan
                 --modules "can can-raw vcan"
                 --timeout 170)
# 77: the harness could not get QEMU or a kernel (not root and nothing installed).
set_tests_properties(vm.socketcan PROPERTIES LABELS vm TIMEOUT 200 SKIP_RETURN_CODE 77)
