# The project outside its build tree (packaging/, docs/packaging.md):
# - install (label `install`): `cmake --install` into a temporary prefix; programs built there
#   with find_package(mocapd) and with pkg-config talk to the installed mocapd.
# - package (label `package`): `cpack -G DEB`, the unpacked package's mocapd and mocapctl, and
#   lintian.
# - python_package (label `install`): clients/python pip-installed (no download) into a venv of
#   /usr/bin/python3, checked and its offline tests run from outside the tree.
# install and package use the tree as built (they never build it) and need everything built
# first, as scripts/test.sh does. Not under sanitizers: their instrumented shared libraries cannot
# be loaded by the plain programs a user builds, and a package of instrumented binaries tests
# nothing real. python_package uses no build output, so it runs under sanitizers too.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME python_package
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_python_package.py
                 --source-dir ${PROJECT_SOURCE_DIR} --version ${PROJECT_VERSION})
set_tests_properties(python_package PROPERTIES LABELS install TIMEOUT 300 SKIP_RETURN_CODE 77)

if(MOCAP_SANITIZE)
  return()
endif()

set(_layout_args
    --build-dir ${CMAKE_BINARY_DIR} --source-dir ${PROJECT_SOURCE_DIR}
    --version ${PROJECT_VERSION} --bindir ${CMAKE_INSTALL_BINDIR} --libdir ${CMAKE_INSTALL_LIBDIR}
    --includedir ${CMAKE_INSTALL_INCLUDEDIR} --sysconfdir ${CMAKE_INSTALL_SYSCONFDIR}
    --datadir ${CMAKE_INSTALL_DATADIR} --mandir ${CMAKE_INSTALL_MANDIR}
    --docdir ${CMAKE_INSTALL_DOCDIR} --man-pages $<BOOL:${MOCAP_MAN_PAGES}>)

add_test(NAME install
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_install.py ${_layout_args})
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 300 SKIP_RETURN_CODE 77)

add_test(NAME package
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_package.py ${_layout_args})
set_tests_properties(package PROPERTIES LABELS package TIMEOUT 300 SKIP_RETURN_CODE 77)
