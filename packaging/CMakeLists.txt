# Installation (`cmake --install build --prefix P`), the exported CMake package mocapd, the
# pkg-config files, man pages, bash completion and the Debian package (`cpack -G DEB`). Added
# after every directory that defines targets. docs/packaging.md describes the result.
include(CMakePackageConfigHelpers)

# --- Libraries -----------------------------------------------------------------------------------
# Installed with their headers. The client and protocol libraries come shared (mocap::client,
# mocap::protocol: what most users link) and static (mocap::client_static,
# mocap::protocol_static); the motion library static only (mocap::motion, which links its
# runtime part mocap::motion_runtime). In the build
# tree the mocap::client / mocap::protocol aliases stay the static libraries the programs link.
# The shared ones are made in protocol/ and clients/cpp/ (mocap_add_shared_twin), where the
# imported targets they link are visible.
set(MOCAP_PUBLIC_LIBRARIES mocap_protocol mocap_client mocap_motion_runtime mocap_motion)
foreach(_library IN LISTS MOCAP_PUBLIC_LIBRARIES ITEMS mocap_protocol_shared mocap_client_shared)
  # Their headers are C++20 (std::span, defaulted comparisons): users compile as C++20 too.
  target_compile_features(${_library} INTERFACE cxx_std_20)
endforeach()
set_target_properties(mocap_protocol_shared PROPERTIES EXPORT_NAME protocol)
set_target_properties(mocap_protocol PROPERTIES EXPORT_NAME protocol_static)
set_target_properties(mocap_client_shared PROPERTIES EXPORT_NAME client)
set_target_properties(mocap_client PROPERTIES EXPORT_NAME client_static)
set_target_properties(mocap_motion PROPERTIES EXPORT_NAME motion)
set_target_properties(mocap_motion_runtime PROPERTIES EXPORT_NAME motion_runtime)

# The static libraries those link (common/*, e.g. mocap::net): a static archive's dependencies,
# PRIVATE ones too, are needed by whoever links it, so they are installed and exported too, as
# archives (mocap::<name>).
mocap_static_link_closure(_linked_archives ${MOCAP_PUBLIC_LIBRARIES})
list(REMOVE_ITEM _linked_archives ${MOCAP_PUBLIC_LIBRARIES})
foreach(_archive IN LISTS _linked_archives)
  string(REGEX REPLACE "^mocap_" "" _export_name "${_archive}")
  set_target_properties(${_archive} PROPERTIES EXPORT_NAME ${_export_name})
endforeach()

install(TARGETS mocap_protocol_shared mocap_client_shared ${MOCAP_PUBLIC_LIBRARIES}
        EXPORT mocapdTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(_linked_archives)
  install(TARGETS ${_linked_archives} EXPORT mocapdTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
foreach(_library IN LISTS MOCAP_PUBLIC_LIBRARIES)
  get_target_property(_library_dir ${_library} SOURCE_DIR)
  install(DIRECTORY ${_library_dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
# Of mocap::net only the headers the client's include: its Endpoint, and TlsClientOptions.
install(FILES ${PROJECT_SOURCE_DIR}/common/net/include/mocap/net/endpoint.hpp
              ${PROJECT_SOURCE_DIR}/common/net/include/mocap/net/tls_client.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mocap/net)

# --- CMake package ---------------------------------------------------------------------------
# 0.x: a minor release may break the API and ABI, so 0.1 accepts 0.1.x only (SameMinorVersion);
# from 1.0 on, the usual SameMajorVersion. The SONAME follows the same rule (MocapInstall.cmake).
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(_compatibility SameMinorVersion)
else()
  set(_compatibility SameMajorVersion)
endif()
set(MOCAP_CMAKE_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mocapd)
install(EXPORT mocapdTargets NAMESPACE mocap:: DESTINATION ${MOCAP_CMAKE_PACKAGE_DIR})
configure_package_config_file(mocapdConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/mocapdConfig.cmake
                              INSTALL_DESTINATION ${MOCAP_CMAKE_PACKAGE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mocapdConfigVersion.cmake
                                 COMPATIBILITY ${_compatibility})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mocapdConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/mocapdConfigVersion.cmake
        DESTINATION ${MOCAP_CMAKE_PACKAGE_DIR})

# --- Programs --------------------------------------------------------------------------------
set(MOCAP_PROGRAMS mocapd mocap mocapctl mocap-view mocap-conformance)
set(_installed_programs "")
foreach(_program IN LISTS MOCAP_PROGRAMS)
  if(TARGET ${_program})
    list(APPEND _installed_programs ${_program})
  endif()
endforeach()
install(TARGETS ${_installed_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Man pages from each program's --help, at build time.
option(MOCAP_MAN_PAGES "Generate and install man pages with help2man" ON)
if(MOCAP_MAN_PAGES)
  find_program(MOCAP_HELP2MAN help2man)
  find_program(MOCAP_GZIP gzip)
  if(NOT MOCAP_HELP2MAN OR NOT MOCAP_GZIP)
    message(FATAL_ERROR "help2man and gzip make the man pages: run scripts/install-deps.sh, or "
                        "configure with -DMOCAP_MAN_PAGES=OFF")
  endif()
  set(_summary_mocapd "motion capture pose server")
  set(_summary_mocap "inspect, fit, loop, retarget, export and play ASF/AMC and BVH motion capture")
  set(_summary_mocapctl "command-line client of a running mocapd")
  set(_summary_mocap-view "OpenGL viewer of the poses a mocapd serves")
  set(_summary_mocap-conformance "protocol conformance suite for mocapd servers")
  set(_man_pages "")
  foreach(_program IN LISTS _installed_programs)
    set(_page ${CMAKE_CURRENT_BINARY_DIR}/man/${_program}.1.gz)
    add_custom_command(OUTPUT ${_page}
                       COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/man
                       COMMAND ${CMAKE_COMMAND} -DHELP2MAN=${MOCAP_HELP2MAN} -DGZIP=${MOCAP_GZIP}
                               -DPROGRAM=$<TARGET_FILE:${_program}>
                               "-DSUMMARY=${_summary_${_program}}" -DVERSION=${PROJECT_VERSION}
                               -DOUTPUT=${_page} -P ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
                       DEPENDS ${_program} ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
                       COMMENT "Man page ${_program}.1 (help2man)"
                       VERBATIM)
    list(APPEND _man_pages ${_page})
  endforeach()
  add_custom_target(mocap_man_pages ALL DEPENDS ${_man_pages})
  install(FILES ${_man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()

# One completion script serves the three commands (it reads their --help when asked).
foreach(_command IN ITEMS mocap mocapctl mocapd)
  install(FILES bash-completion/mocap-completion.bash
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME ${_command})
endforeach()

# --- Configuration, service files, examples, docs ----------------------------------------------
file(GLOB _udev_rules CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/udev/*.rules)
install(FILES ${_udev_rules} DESTINATION lib/udev/rules.d)
# Units are installed at install time (below); config/systemd/NAME.sysusers -> sysusers.d/NAME.conf.
file(GLOB _systemd_units CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/systemd/*.service
     ${PROJECT_SOURCE_DIR}/config/systemd/*.socket)
file(GLOB _sysusers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/systemd/*.sysusers)
foreach(_file IN LISTS _sysusers)
  get_filename_component(_name ${_file} NAME_WE)
  install(FILES ${_file} DESTINATION lib/sysusers.d RENAME ${_name}.conf)
endforeach()
file(GLOB _rig_examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/rigs/*.toml)
install(FILES ${_rig_examples} DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples/rigs)
install(FILES ${PROJECT_SOURCE_DIR}/README.md debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/protocol/SPEC.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/protocol)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)

# Debian wants the changelog gzipped in the doc folder (native package: changelog.gz).
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
                   COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog
                           ${CMAKE_CURRENT_BINARY_DIR}/changelog
                   COMMAND gzip -9nf ${CMAKE_CURRENT_BINARY_DIR}/changelog
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog VERBATIM)
add_custom_target(mocap_changelog ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Files that name installed paths (pkg-config files, the systemd unit) and the config, whose
# place depends on the prefix (/usr keeps it in /etc), are written at install time.
set(_client_libs_private "")
mocap_static_link_closure(_client_archives mocap_client)
list(REMOVE_ITEM _client_archives mocap_client mocap_protocol)
foreach(_archive IN LISTS _client_archives)
  get_target_property(_output_name ${_archive} OUTPUT_NAME)
  if(NOT _output_name)
    set(_output_name ${_archive})
  endif()
  string(APPEND _client_libs_private " -l${_output_name}")
endforeach()
string(STRIP "${_client_libs_private}" _client_libs_private)
set(_archive_files "")
foreach(_archive IN LISTS MOCAP_PUBLIC_LIBRARIES _linked_archives)
  list(APPEND _archive_files $<TARGET_FILE_NAME:${_archive}>)
endforeach()
install(CODE "
set(MOCAP_SOURCE_DIR [==[${PROJECT_SOURCE_DIR}]==])
set(MOCAP_WORK_DIR [==[${CMAKE_CURRENT_BINARY_DIR}/install-time]==])
set(MOCAP_VERSION [==[${PROJECT_VERSION}]==])
set(MOCAP_CLIENT_LIBS_PRIVATE [==[${_client_libs_private}]==])
set(MOCAP_ARCHIVES [==[${_archive_files}]==])
set(MOCAP_SYSTEMD_UNITS [==[${_systemd_units}]==])
set(MOCAP_STRIP [==[${CMAKE_STRIP}]==])
set(MOCAP_BINDIR [==[${CMAKE_INSTALL_BINDIR}]==])
set(MOCAP_LIBDIR [==[${CMAKE_INSTALL_LIBDIR}]==])
set(MOCAP_INCLUDEDIR [==[${CMAKE_INSTALL_INCLUDEDIR}]==])
set(MOCAP_SYSCONFDIR [==[${CMAKE_INSTALL_SYSCONFDIR}]==])
set(MOCAP_DOCDIR [==[${CMAKE_INSTALL_DOCDIR}]==])
include([==[${CMAKE_CURRENT_SOURCE_DIR}/install_time.cmake]==])
")

# --- Debian package: cpack -G DEB (from the build tree) ------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mocapd)
set(CPACK_PACKAGE_VENDOR "mocapd maintainers")
set(CPACK_PACKAGE_CONTACT "Mocapd maintainers <maintainers@users.noreply.mocapd.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "motion capture pose server, clients and tools")
# Debian wants the extended description in lines of at most 80 characters.
set(CPACK_PACKAGE_DESCRIPTION
    "mocapd serves Acclaim ASF/AMC motion capture as poses at any time over a
documented socket protocol, fitted with error-bounded B-splines and looped into
seamless travelling cycles, and drives servo rigs inside a safety envelope.
The package holds the server and its systemd unit, the mocap offline tool, the
mocapctl client, the mocap-view viewer, the protocol conformance suite, and the
C++ client, protocol and motion libraries with headers, a CMake package and
pkg-config files.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
# Library dependencies from dpkg-shlibdeps; adduser for the maintainer scripts.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
# A shlibs file and the ldconfig trigger for the two shared libraries.
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS_POLICY ">=")
# Our own postinst/postrm replace the ones CPack would write with an ldconfig call, so the
# ldconfig trigger (debian/triggers, as dh_makeshlibs writes it) does that job.
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles ${CMAKE_CURRENT_SOURCE_DIR}/debian/triggers
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
