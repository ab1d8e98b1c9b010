# Writes the gzipped man page of one program from its --help (help2man), at build time.
# cmake -DHELP2MAN=... -DGZIP=... -DPROGRAM=/path/to/prog -DSUMMARY="..." -DVERSION=0.1.0
#       -DOUTPUT=/path/prog.1.gz -P man_page.cmake
# A program with CLI11 subcommands gets a SUBCOMMANDS section holding each one's --help.
foreach(_var IN ITEMS HELP2MAN GZIP PROGRAM SUMMARY VERSION OUTPUT)
  if(NOT DEFINED ${_var})
    message(FATAL_ERROR "man_page.cmake: -D${_var}=... is required")
  endif()
endforeach()

get_filename_component(_program_dir "${PROGRAM}" DIRECTORY)
get_filename_component(_program_name "${PROGRAM}" NAME)
# Run it by bare name through PATH so its usage lines say "mocapd", not the build path.
set(ENV{PATH} "${_program_dir}:$ENV{PATH}")

# Roff text of a --help output, shown as it is printed (no filling, minus signs for dashes).
function(_mocap_roff_verbatim out text)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REPLACE "-" "\\-" text "${text}")
  # A line starting with . or ' would be a roff request: \& before it makes it text.
  string(REGEX REPLACE "\n([.'])" "\n\\\\&\\1" text "\n${text}")
  set(${out} ".nf${text}\n.fi\n" PARENT_SCOPE)
endfunction()

execute_process(COMMAND "${_program_name}" --help OUTPUT_VARIABLE _help RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "man_page.cmake: '${_program_name} --help' exited with ${_rc}")
endif()

set(_help2man_args --no-info "--version-string=${VERSION}" "--name=${SUMMARY}" --section=1)
set(_include "")
string(FIND "${_help}" "\nSubcommands:\n" _at)
if(_at GREATER -1)
  string(SUBSTRING "${_help}" ${_at} -1 _subcommand_block)
  string(REGEX MATCHALL "\n  [a-z][a-z0-9_-]*" _subcommands "${_subcommand_block}")
  foreach(_subcommand IN LISTS _subcommands)
    string(STRIP "${_subcommand}" _subcommand)
    execute_process(COMMAND "${_program_name}" ${_subcommand} --help OUTPUT_VARIABLE _sub_help
                    RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR
              "man_page.cmake: '${_program_name} ${_subcommand} --help' exited with ${_rc}")
    endif()
    string(STRIP "${_sub_help}" _sub_help)
    _mocap_roff_verbatim(_roff "${_sub_help}")
    string(APPEND _include ".SS ${_subcommand}\n${_roff}")
  endforeach()
endif()

get_filename_component(_output_dir "${OUTPUT}" DIRECTORY)
set(_page "${_output_dir}/${_program_name}.1")
if(_include)
  file(WRITE "${_page}.include" "[SUBCOMMANDS]\n${_include}")
  list(APPEND _help2man_args "--include=${_page}.include")
endif()
execute_process(COMMAND "${HELP2MAN}" ${_help2man_args} "--output=${_page}" "${_program_name}"
                RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "man_page.cmake: help2man failed for ${_program_name} (${_rc})")
endif()
# -n: no name or time stamp in the gzip header, so the page is reproducible.
execute_process(COMMAND "${GZIP}" -9nf "${_page}" RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "man_page.cmake: gzip ${_page} failed (${_rc})")
endif()
