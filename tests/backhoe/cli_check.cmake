# Runs the backhoe executable and checks what it did (used by the CTest tests backhoe/cli/*,
# registered in examples/backhoe/CMakeLists.txt).
#
#   cmake -DPROGRAM=<exe> -DARGS=<a|b|c> -DEXPECT_EXIT=<n> -DEXPECT_REGEX=<regex>
#         [-DCLEAN_DIR=<dir>] [-DEXPECT_FILES=<f1|f2>] [-DEXPECT_ROWS=<file=n|...>]
#         [-DLONG_LINE_FILE=<path>] [-DBIG_FILE=<path>] [-DMANY_WAYPOINTS_FILE=<path>] -P cli_check.cmake
#
# Written before the run, for the waypoint reader's limits (made here rather than kept in the
# source tree): LONG_LINE_FILE one line of 80 KiB ("0,0,0,..."), BIG_FILE 16 MiB of comment lines
# and one line more, MANY_WAYPOINTS_FILE 101,000 waypoints at t = 0, 1, 2, ... s (1.6 MB).
#
# Lists are separated by '|', since add_test splits its arguments at ';'.
#
# Passes (prints "cli_check: passed") only if the exit status is EXPECT_EXIT, the combined output
# matches EXPECT_REGEX, and every file of EXPECT_FILES exists in CLEAN_DIR, is not empty, has no
# leftover temporary (.part) twin, and has the number of lines EXPECT_ROWS gives, and no temporary
# folder of the run (.NAME.tmp-*, .NAME.old-*) is left beside CLEAN_DIR.

foreach(var PROGRAM EXPECT_EXIT EXPECT_REGEX)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "cli_check: ${var} is not set")
  endif()
endforeach()

foreach(var ARGS EXPECT_FILES EXPECT_ROWS)
  if(DEFINED ${var})
    string(REPLACE "|" ";" ${var} "${${var}}")
  endif()
endforeach()

if(DEFINED CLEAN_DIR AND NOT CLEAN_DIR STREQUAL "")
  file(REMOVE_RECURSE "${CLEAN_DIR}")
endif()

if(DEFINED LONG_LINE_FILE AND NOT LONG_LINE_FILE STREQUAL "")
  string(REPEAT "0," 40960 _line)
  file(WRITE "${LONG_LINE_FILE}" "${_line}\n")
endif()
if(DEFINED BIG_FILE AND NOT BIG_FILE STREQUAL "")
  string(REPEAT "# a comment line of 32 bytes...\n" 524288 _lines)  # 32 bytes x 2^19 = 16 MiB
  file(WRITE "${BIG_FILE}" "${_lines}# and one more line\n")
endif()

if(DEFINED MANY_WAYPOINTS_FILE AND NOT MANY_WAYPOINTS_FILE STREQUAL "")
  # 101 blocks of 1,000 lines "<i><jjj>,1.6,1.6,1.3": one string(APPEND) a line would take minutes
  set(_block "")
  foreach(j RANGE 1000 1999)
    string(SUBSTRING "${j}" 1 3 _j)
    string(APPEND _block "@${_j},1.6,1.6,1.3\n")
  endforeach()
  file(WRITE "${MANY_WAYPOINTS_FILE}" "")
  foreach(i RANGE 0 100)
    string(REPLACE "@" "${i}" _lines "${_block}")
    file(APPEND "${MANY_WAYPOINTS_FILE}" "${_lines}")
  endforeach()
endif()

execute_process(COMMAND "${PROGRAM}" ${ARGS}
                RESULT_VARIABLE rc
                OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
set(all "${out}${err}")
message(STATUS "cli_check: ${PROGRAM} ${ARGS}\n-- exit status: ${rc}\n${all}")

if(NOT rc STREQUAL "${EXPECT_EXIT}")
  message(FATAL_ERROR "cli_check: expected exit status ${EXPECT_EXIT}, got ${rc}")
endif()
if(NOT all MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "cli_check: the output does not match '${EXPECT_REGEX}'")
endif()

foreach(f IN LISTS EXPECT_FILES)
  if(f STREQUAL "")
    continue()
  endif()
  set(p "${CLEAN_DIR}/${f}")
  if(NOT EXISTS "${p}")
    message(FATAL_ERROR "cli_check: expected output file ${p} is missing")
  endif()
  file(SIZE "${p}" size)
  if(size EQUAL 0)
    message(FATAL_ERROR "cli_check: output file ${p} is empty")
  endif()
  if(EXISTS "${p}.part")
    message(FATAL_ERROR "cli_check: temporary file ${p}.part was left behind")
  endif()
endforeach()

# the run's temporary folder (an output set's, mbkin/io/output_set.hpp) is not left beside the set
if(DEFINED CLEAN_DIR AND NOT CLEAN_DIR STREQUAL "")
  get_filename_component(_parent "${CLEAN_DIR}" DIRECTORY)
  get_filename_component(_name "${CLEAN_DIR}" NAME)
  file(GLOB _left LIST_DIRECTORIES true "${_parent}/.${_name}.tmp-*" "${_parent}/.${_name}.old-*")
  if(_left)
    message(FATAL_ERROR "cli_check: temporaries were left beside ${CLEAN_DIR}: ${_left}")
  endif()
endif()

foreach(entry IN LISTS EXPECT_ROWS)
  string(REPLACE "=" ";" pair "${entry}")
  list(GET pair 0 f)
  list(GET pair 1 n)
  file(STRINGS "${CLEAN_DIR}/${f}" lines)
  list(LENGTH lines count)
  if(NOT count EQUAL n)
    message(FATAL_ERROR "cli_check: ${f} has ${count} lines, expected ${n}")
  endif()
endforeach()

message("cli_check: passed")
