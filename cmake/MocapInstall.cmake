# Helpers for installing the project's libraries (used by packaging/CMakeLists.txt).

# mocap_resolve_target(OUT NAME): the real target behind NAME (an ALIAS resolves to what it
# names), or "" when NAME is no target of this build (a linker flag, an imported target).
function(mocap_resolve_target out name)
  set(${out} "" PARENT_SCOPE)
  if(NOT TARGET "${name}")
    return()
  endif()
  get_target_property(_aliased "${name}" ALIASED_TARGET)
  if(_aliased)
    set(name "${_aliased}")
  endif()
  get_target_property(_imported "${name}" IMPORTED)
  if(NOT _imported)
    set(${out} "${name}" PARENT_SCOPE)
  endif()
endfunction()

# mocap_static_link_closure(OUT TARGET...): every static library of this build that the given
# targets link, directly or through each other, PUBLIC or PRIVATE (a static library's PRIVATE
# dependencies are still needed by whoever links it). Entries wrapped in $<BUILD_INTERFACE:...>
# are build-tree only and skipped; $<LINK_ONLY:...> is unwrapped.
function(mocap_static_link_closure out)
  set(_seen "")
  set(_queue ${ARGN})
  while(_queue)
    list(POP_FRONT _queue _name)
    mocap_resolve_target(_target "${_name}")
    if(NOT _target OR _target IN_LIST _seen)
      continue()
    endif()
    list(APPEND _seen "${_target}")
    get_target_property(_links "${_target}" LINK_LIBRARIES)
    foreach(_link IN LISTS _links)
      if(_link MATCHES "^\\$<LINK_ONLY:([^$<>]+)>$")
        set(_link "${CMAKE_MATCH_1}")
      endif()
      if(NOT _link MATCHES "\\$<")
        list(APPEND _queue "${_link}")
      endif()
    endforeach()
  endwhile()
  set(_static "")
  foreach(_target IN LISTS _seen)
    get_target_property(_type "${_target}" TYPE)
    if(_type STREQUAL "STATIC_LIBRARY")
      list(APPEND _static "${_target}")
    endif()
  endforeach()
  set(${out} "${_static}" PARENT_SCOPE)
endfunction()

# mocap_add_shared_twin(STATIC_TARGET SHARED_TARGET): STATIC_TARGET again as a shared library with
# the same output name (libX.a and libX.so side by side), the same sources, include directories,
# definitions and options, read from the static target. Call it in the static target's own
# directory (its imported dependencies are visible only there) and deferred, so sources and
# settings added further down that CMakeLists.txt are picked up:
#   cmake_language(DEFER CALL mocap_add_shared_twin mocap_client mocap_client_shared)
# Dependencies that have a twin of their own link the twin; the other static libraries are linked
# in (and built position-independent for it). SOVERSION is MAJOR.MINOR while MAJOR is 0 (0.x
# minor releases may break the ABI), MAJOR after; VERSION is the project version.
function(mocap_add_shared_twin static_target shared_target)
  get_target_property(_dir "${static_target}" SOURCE_DIR)
  get_target_property(_sources "${static_target}" SOURCES)
  set(_absolute_sources "")
  foreach(_source IN LISTS _sources)
    if(_source MATCHES "^\\$<" OR IS_ABSOLUTE "${_source}")
      list(APPEND _absolute_sources "${_source}")
    else()
      list(APPEND _absolute_sources "${_dir}/${_source}")
    endif()
  endforeach()
  add_library(${shared_target} SHARED ${_absolute_sources})

  foreach(_property IN ITEMS INCLUDE_DIRECTORIES INTERFACE_INCLUDE_DIRECTORIES
                             COMPILE_DEFINITIONS INTERFACE_COMPILE_DEFINITIONS COMPILE_OPTIONS
                             INTERFACE_COMPILE_OPTIONS COMPILE_FEATURES INTERFACE_COMPILE_FEATURES)
    get_target_property(_value "${static_target}" ${_property})
    if(_value)
      set_property(TARGET ${shared_target} PROPERTY ${_property} "${_value}")
    endif()
  endforeach()

  # LINK_LIBRARIES holds every direct dependency; INTERFACE_LINK_LIBRARIES the PUBLIC ones plus
  # $<LINK_ONLY:...> for the PRIVATE ones, which a shared library keeps to itself.
  get_target_property(_links "${static_target}" LINK_LIBRARIES)
  get_target_property(_interface_links "${static_target}" INTERFACE_LINK_LIBRARIES)
  set(_shared_links "")
  foreach(_link IN LISTS _links)
    mocap_resolve_target(_target "${_link}")
    if(_target)
      get_property(_twin TARGET "${_target}" PROPERTY MOCAP_SHARED_TWIN)
      get_target_property(_type "${_target}" TYPE)
      if(_twin)
        set(_link "${_twin}")
      elseif(_type STREQUAL "STATIC_LIBRARY")
        set_property(TARGET "${_target}" PROPERTY POSITION_INDEPENDENT_CODE ON)
      endif()
    endif()
    list(APPEND _shared_links "${_link}")
  endforeach()
  set(_shared_interface_links "")
  foreach(_link IN LISTS _interface_links)
    if(_link MATCHES "^\\$<LINK_ONLY:")
      continue()
    endif()
    mocap_resolve_target(_target "${_link}")
    if(_target)
      get_property(_twin TARGET "${_target}" PROPERTY MOCAP_SHARED_TWIN)
      if(_twin)
        set(_link "${_twin}")
      endif()
    endif()
    list(APPEND _shared_interface_links "${_link}")
  endforeach()
  set_property(TARGET ${shared_target} PROPERTY LINK_LIBRARIES "${_shared_links}")
  set_property(TARGET ${shared_target} PROPERTY INTERFACE_LINK_LIBRARIES
                                                "${_shared_interface_links}")

  get_target_property(_output_name "${static_target}" OUTPUT_NAME)
  if(NOT _output_name)
    set(_output_name "${static_target}")
  endif()
  if(PROJECT_VERSION_MAJOR EQUAL 0)
    set(_soversion "${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}")
  else()
    set(_soversion "${PROJECT_VERSION_MAJOR}")
  endif()
  set_target_properties(${shared_target} PROPERTIES OUTPUT_NAME "${_output_name}"
                        VERSION "${PROJECT_VERSION}" SOVERSION "${_soversion}")
  set_property(TARGET "${static_target}" PROPERTY MOCAP_SHARED_TWIN "${shared_target}")
endfunction()
