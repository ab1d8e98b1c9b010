# mocap::rig: joint channels -> actuator setpoints, the safety envelope, device wire codecs
# and backends. A leaf library: it includes no motion or protocol headers.
option(MOCAP_RIG_SOCKETCAN "Build the SocketCAN rig backend (ODrive, MIT, CiA 402)" ON)
option(MOCAP_RIG_HID "Build the HID servo board rig backend" ON)
option(MOCAP_RIG_USB "Build the USB (Pololu Maestro) rig backend" ON)
option(MOCAP_RIG_SIM "Build the in-process simulated rig backend" ON)

find_package(tomlplusplus REQUIRED)

file(GLOB MOCAP_RIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/codec/*.cpp)
if(MOCAP_RIG_SIM)
  file(GLOB MOCAP_RIG_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
  list(APPEND MOCAP_RIG_SOURCES ${MOCAP_RIG_SIM_SOURCES})
endif()

if(MOCAP_RIG_SOCKETCAN)
  file(GLOB MOCAP_RIG_SOCKETCAN_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/socketcan/*.cpp)
  list(APPEND MOCAP_RIG_SOURCES ${MOCAP_RIG_SOCKETCAN_SOURCES})
endif()

if(MOCAP_RIG_HID OR MOCAP_RIG_USB)
  find_package(PkgConfig REQUIRED)
endif()
if(MOCAP_RIG_HID)
  # The hidraw flavour: talks to /dev/hidraw* (uhid devices included), not to usbfs.
  pkg_check_modules(HIDAPI_HIDRAW REQUIRED IMPORTED_TARGET hidapi-hidraw)
  file(GLOB MOCAP_RIG_HID_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hid/*.cpp)
  list(APPEND MOCAP_RIG_SOURCES ${MOCAP_RIG_HID_SOURCES})
endif()
if(MOCAP_RIG_USB)
  pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
  file(GLOB MOCAP_RIG_USB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/usb/*.cpp)
  list(APPEND MOCAP_RIG_SOURCES ${MOCAP_RIG_USB_SOURCES})
endif()

add_library(mocap_rig STATIC ${MOCAP_RIG_SOURCES})
add_library(mocap::rig ALIAS mocap_rig)
target_include_directories(mocap_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mocap_rig PRIVATE mocap::build_flags tomlplusplus::tomlplusplus)
if(MOCAP_RIG_SIM)
  target_compile_definitions(mocap_rig PUBLIC MOCAP_RIG_HAS_SIM=1)
endif()
if(MOCAP_RIG_HID)
  target_compile_definitions(mocap_rig PUBLIC MOCAP_RIG_HAS_HID=1)
  target_link_libraries(mocap_rig PRIVATE PkgConfig::HIDAPI_HIDRAW)
endif()
if(MOCAP_RIG_USB)
  target_compile_definitions(mocap_rig PUBLIC MOCAP_RIG_HAS_USB=1)
  target_link_libraries(mocap_rig PRIVATE PkgConfig::LIBUSB)
endif()
if(MOCAP_RIG_SOCKETCAN)
  target_compile_definitions(mocap_rig PUBLIC MOCAP_RIG_HAS_SOCKETCAN=1)
endif()
