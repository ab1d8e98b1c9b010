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
set_tests_properties(vm.socketcan PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 200 SKIP_RETURN_CODE 77)

# mocapd itself driving ODrive, MIT and CiA 402 rigs on vcan0 (RIG_CONTROL, SIGUSR1, watchdog).
# Not in sanitizer builds: an ASan mocapd under TCG needs longer than the VM's time budget for
# the four cases (the in-process DaemonRig tests cover the same paths under ASan).
if(NOT MOCAP_SANITIZE)
add_test(NAME vm.daemon_rig
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                 --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/daemon_rig.sh
                 --bin-dir ${CMAKE_BINARY_DIR}/bin
                 --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                 --extra-rig-dir ${CMAKE_CURRENT_SOURCE_DIR}/rigs
                 --cache-dir ${MOCAP_VM_CACHE_DIR}
                 --work-dir ${CMAKE_CURRENT_BINARY_DIR}/daemon_rig
                 --modules "can can-raw vcan"
                 --program mocapd
                 --program mocapctl
                 --timeout 230)
set_tests_properties(vm.daemon_rig PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 260 SKIP_RETURN_CODE 77)
endif()

# USB servo devices on the real kernel paths: an HID board played through uhid (hidraw +
# hidapi), and a Maestro played by a FunctionFS gadget behind dummy_hcd (libusb).
if(MOCAP_RIG_HID OR MOCAP_RIG_USB)
  mocap_add_executable(mocap-vm-usb-check usb_check.cpp)
  target_link_libraries(mocap-vm-usb-check PRIVATE mocap::rig CLI11::CLI11)
endif()
if(MOCAP_RIG_HID)
  add_test(NAME vm.hid
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                   --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/hid.sh
                   --bin-dir ${CMAKE_BINARY_DIR}/bin
                   --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                   --cache-dir ${MOCAP_VM_CACHE_DIR}
                   --work-dir ${CMAKE_CURRENT_BINARY_DIR}/hid
                   --modules "hid uhid hid-generic"
                   --program mocap-vm-usb-check
                   --timeout 170)
  set_tests_properties(vm.hid PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 200 SKIP_RETURN_CODE 77)
  # mocapd itself driving the uhid board (hidapi by VID/PID): unplug/replug, re-arm, e-stop.
  # Not in sanitizer builds, like vm.daemon_rig (an ASan mocapd under TCG is too slow).
  mocap_add_executable(mocap-vm-daemon-hid-check daemon_hid_check.cpp)
  target_link_libraries(mocap-vm-daemon-hid-check PRIVATE mocap::rig CLI11::CLI11)
  if(NOT MOCAP_SANITIZE)
    add_test(NAME vm.daemon_hid
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                     --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/daemon_hid.sh
                     --bin-dir ${CMAKE_BINARY_DIR}/bin
                     --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                     --extra-rig-dir ${CMAKE_CURRENT_SOURCE_DIR}/rigs
                     --cache-dir ${MOCAP_VM_CACHE_DIR}
                     --work-dir ${CMAKE_CURRENT_BINARY_DIR}/daemon_hid
                     --modules "hid uhid hid-generic"
                     --program mocapd
                     --program mocapctl
                     --program mocap-vm-daemon-hid-check
                     --timeout 200)
    set_tests_properties(vm.daemon_hid PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 230 SKIP_RETURN_CODE 77)
  endif()
endif()
if(MOCAP_RIG_USB)
  mocap_add_executable(mocap-vm-maestro-gadget maestro_gadget.cpp)
  target_link_libraries(mocap-vm-maestro-gadget PRIVATE mocap::rig CLI11::CLI11)
  add_test(NAME vm.usb
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                   --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/usb.sh
                   --bin-dir ${CMAKE_BINARY_DIR}/bin
                   --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                   --cache-dir ${MOCAP_VM_CACHE_DIR}
                   --work-dir ${CMAKE_CURRENT_BINARY_DIR}/usb
                   --modules "usb-common usbcore udc-core dummy_hcd configfs libcomposite usb_f_fs"
                   --program mocap-vm-usb-check
                   --program mocap-vm-maestro-gadget
                   --timeout 170)
  set_tests_properties(vm.usb PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 200 SKIP_RETURN_CODE 77)
  # mocapd itself driving the Maestro gadget (libusb by VID/PID): unplug/replug, re-arm, e-stop.
  # Not in sanitizer builds, like vm.daemon_rig (an ASan mocapd under TCG is too slow).
  if(NOT MOCAP_SANITIZE)
    add_test(NAME vm.daemon_usb
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                     --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/daemon_usb.sh
                     --bin-dir ${CMAKE_BINARY_DIR}/bin
                     --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                     --extra-rig-dir ${CMAKE_CURRENT_SOURCE_DIR}/rigs
                     --cache-dir ${MOCAP_VM_CACHE_DIR}
                     --work-dir ${CMAKE_CURRENT_BINARY_DIR}/daemon_usb
                     --modules "usb-common usbcore udc-core dummy_hcd configfs libcomposite usb_f_fs"
                     --program mocapd
                     --program mocapctl
                     --program mocap-vm-usb-check
                     --program mocap-vm-maestro-gadget
                     --timeout 200)
    set_tests_properties(vm.daemon_usb PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 230 SKIP_RETURN_CODE 77)
  endif()
endif()

# mocap-bench-rig-timing on vcan (12 ODrive axes at 1 kHz) and over uhid (HID at 1 kHz):
# 1 s loops check the path, MOCAP_VM_BENCH=1 runs the 10 s measurement (docs/PERFORMANCE.md).
if(MOCAP_RIG_HID AND MOCAP_BUILD_BENCHMARKS AND NOT MOCAP_SANITIZE)
  add_test(NAME vm.rig_timing
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vm-test.sh
                   --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/rig_timing.sh
                   --bin-dir ${CMAKE_BINARY_DIR}/bin
                   --rig-dir ${CMAKE_SOURCE_DIR}/config/rigs
                   --extra-rig-dir ${CMAKE_CURRENT_SOURCE_DIR}/rigs
                   --cache-dir ${MOCAP_VM_CACHE_DIR}
                   --work-dir ${CMAKE_CURRENT_BINARY_DIR}/rig_timing
                   --modules "can can-raw vcan hid uhid hid-generic"
                   --program mocap-bench-rig-timing
                   --timeout 170)
  set_tests_properties(vm.rig_timing PROPERTIES LABELS vm RESOURCE_LOCK qemu_vm TIMEOUT 200 SKIP_RETURN_CODE 77)
endif()
