# Runs at install time (install(CODE) in packaging/CMakeLists.txt), when the real prefix is known:
# `cmake --install build --prefix P`, or /usr with DESTDIR set when cpack builds the .deb. Files
# that name installed paths are written here rather than at configure time, so they are right
# for whatever prefix the tree is installed to.
#
# Set by the caller: MOCAP_SOURCE_DIR, MOCAP_WORK_DIR, MOCAP_VERSION, MOCAP_CLIENT_LIBS_PRIVATE,
# MOCAP_SYSTEMD_UNITS (unit files, absolute), MOCAP_ARCHIVES (installed static library names), MOCAP_STRIP, and the GNUInstallDirs values
# MOCAP_BINDIR, MOCAP_LIBDIR, MOCAP_INCLUDEDIR, MOCAP_SYSCONFDIR, MOCAP_DOCDIR (relative to the
# prefix, or absolute).

cmake_policy(VERSION 3.25)  # include() gave this file its own policy scope

# GNUInstallDirs' rule applied to the install-time prefix: an absolute setting stays, a
# relative one goes under the prefix, except that prefix /usr keeps its configuration in /etc.
function(_mocap_full_dir out dir)
  if(IS_ABSOLUTE "${dir}")
    set(${out} "${dir}" PARENT_SCOPE)
  elseif(out STREQUAL "MOCAP_INSTALL_FULL_SYSCONFDIR" AND CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(${out} "/${dir}" PARENT_SCOPE)
  else()
    set(${out} "${CMAKE_INSTALL_PREFIX}/${dir}" PARENT_SCOPE)
  endif()
endfunction()

set(MOCAP_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
foreach(_kind IN ITEMS BINDIR LIBDIR INCLUDEDIR SYSCONFDIR DOCDIR)
  _mocap_full_dir(MOCAP_INSTALL_FULL_${_kind} "${MOCAP_${_kind}}")
endforeach()

# One work folder per destination, so concurrent installs to different places do not share it.
string(MD5 _destination_hash "$ENV{DESTDIR}|${CMAKE_INSTALL_PREFIX}")
set(_work "${MOCAP_WORK_DIR}/${_destination_hash}")

# Copies TEMPLATE to OUTPUT with the @MOCAP_...@ names below replaced and nothing else touched
# (a unit's `SystemCallFilter=@system-service`, or a comment saying "@...@", stay as they are).
function(_mocap_fill_template template output)
  file(READ "${template}" _text)
  foreach(_name IN ITEMS MOCAP_INSTALL_PREFIX MOCAP_INSTALL_FULL_BINDIR MOCAP_INSTALL_FULL_LIBDIR
                         MOCAP_INSTALL_FULL_INCLUDEDIR MOCAP_INSTALL_FULL_SYSCONFDIR
                         MOCAP_INSTALL_FULL_DOCDIR MOCAP_VERSION MOCAP_CLIENT_LIBS_PRIVATE)
    string(REPLACE "@${_name}@" "${${_name}}" _text "${_text}")
  endforeach()
  file(WRITE "${output}" "${_text}")
endfunction()

foreach(_pc IN ITEMS mocap-protocol mocap-client)
  _mocap_fill_template("${MOCAP_SOURCE_DIR}/packaging/${_pc}.pc.in" "${_work}/${_pc}.pc")
  file(INSTALL "${_work}/${_pc}.pc" DESTINATION "${MOCAP_INSTALL_FULL_LIBDIR}/pkgconfig")
endforeach()

# Units name the installed mocapd, config and docs (@MOCAP_INSTALL_FULL_BINDIR@, ...).
foreach(_unit IN LISTS MOCAP_SYSTEMD_UNITS)
  get_filename_component(_unit_name "${_unit}" NAME)
  _mocap_fill_template("${_unit}" "${_work}/${_unit_name}")
  file(INSTALL "${_work}/${_unit_name}" DESTINATION "${CMAKE_INSTALL_PREFIX}/lib/systemd/system")
endforeach()

# The reference config (every key at its default) is the installed config; the .deb marks it a
# conffile.
file(INSTALL "${MOCAP_SOURCE_DIR}/config/mocapd.reference.toml"
     DESTINATION "${MOCAP_INSTALL_FULL_SYSCONFDIR}/mocapd" RENAME mocapd.toml)

# SYSCONFDIR/mocapd/tls, the place for [server.tls]'s certificate and key (docs/server.md
# "Running on a network"): installed empty so that dpkg owns it. The usual 0755 here (lintian
# wants packaged folders so); the .deb's postinst makes it root:mocapd 0750 (dpkg-statoverride),
# and a source install does that by hand.
file(MAKE_DIRECTORY "${_work}/tls")
file(INSTALL "${_work}/tls" DESTINATION "${MOCAP_INSTALL_FULL_SYSCONFDIR}/mocapd"
     DIR_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                     WORLD_EXECUTE)

# `cmake --install --strip` (and cpack, CPACK_STRIP_FILES) strips programs and shared libraries;
# static archives lose their debug sections too, as Debian's dh_strip does.
if(CMAKE_INSTALL_DO_STRIP AND MOCAP_STRIP)
  foreach(_archive IN LISTS MOCAP_ARCHIVES)
    set(_path "$ENV{DESTDIR}${MOCAP_INSTALL_FULL_LIBDIR}/${_archive}")
    execute_process(COMMAND "${MOCAP_STRIP}" --strip-debug --remove-section=.comment
                            --remove-section=.note --enable-deterministic-archives "${_path}"
                    RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR "strip --strip-debug ${_path} failed (${_rc})")
    endif()
  endforeach()
endif()
