# Runs a producer of animation.html, then headless Chromium on the page's self-test (#selftest:
# mbkin/io/animation_page.hpp), and checks the report it writes into the page. Run by
# browser_check.sh (which skips without a browser):
#
#   cmake -DCHROMIUM=chromium -DPROGRAM=<exe> -DARGS=<a|b|c> -DEXPECT_EXIT=<n> -DOUT=<dir>
#         -DEXPECT=<key=value|...> [-DAT_LEAST=<key=value|...>] [-DMATCH=<regex>] -P browser_check.cmake
#
# ARGS: the producer's arguments ('|'-separated); OUT: the folder it writes (removed first), which
# must then hold animation.html; EXPECT: report keys that must equal the values given (numbers,
# true/false, strings); AT_LEAST: numeric keys that must be at least the values given; MATCH: a
# regex the producer's output must match.
cmake_minimum_required(VERSION 3.19)  # string(JSON)
foreach(var ARGS EXPECT AT_LEAST)
  string(REPLACE "|" ";" ${var} "${${var}}")
endforeach()

file(REMOVE_RECURSE "${OUT}")
execute_process(COMMAND "${PROGRAM}" ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc STREQUAL "${EXPECT_EXIT}")
  message(FATAL_ERROR "browser_check: ${PROGRAM} exited with ${rc}, expected ${EXPECT_EXIT}:\n${out}${err}")
endif()
if(DEFINED MATCH AND NOT "${out}${err}" MATCHES "${MATCH}")
  message(FATAL_ERROR "browser_check: the output of ${PROGRAM} does not match '${MATCH}':\n${out}${err}")
endif()
set(page "${OUT}/animation.html")
if(NOT EXISTS "${page}")
  message(FATAL_ERROR "browser_check: ${PROGRAM} wrote no ${page}:\n${out}${err}")
endif()
file(SIZE "${page}" bytes)

# a profile of its own, new each run; software WebGL (SwiftShader) in the headless browser
set(profile "${OUT}-chromium-profile")
file(REMOVE_RECURSE "${profile}")
file(MAKE_DIRECTORY "${profile}")
string(TIMESTAMP t0 "%s")
execute_process(
  COMMAND "${CHROMIUM}" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run
          --disable-background-networking --disable-component-update --disable-sync
          --use-angle=swiftshader --enable-unsafe-swiftshader --window-size=1280,800
          "--user-data-dir=${profile}" --dump-dom "file://${page}#selftest"
  RESULT_VARIABLE crc OUTPUT_VARIABLE dom ERROR_VARIABLE cerr TIMEOUT 90)
string(TIMESTAMP t1 "%s")
file(REMOVE_RECURSE "${profile}")
if(NOT crc EQUAL 0)
  message(FATAL_ERROR "browser_check: ${CHROMIUM} failed (${crc}):\n${cerr}")
endif()
if(NOT dom MATCHES "<pre id=\"selftest\" data-ok=\"(true|false)\">([^<]*)</pre>")
  message(FATAL_ERROR "browser_check: the page wrote no self-test report (a script error?); the browser's log:\n${cerr}")
endif()
set(report "${CMAKE_MATCH_2}")
# the DOM is serialized as HTML: text has &, < and > escaped
string(REPLACE "&lt;" "<" report "${report}")
string(REPLACE "&gt;" ">" report "${report}")
string(REPLACE "&amp;" "&" report "${report}")
math(EXPR seconds "${t1} - ${t0}")
message(STATUS "browser_check: ${page}: ${bytes} bytes; chromium ran ${seconds} s; report:\n${report}")

set(failures "")
foreach(kv IN LISTS EXPECT)
  string(REGEX MATCH "^([^=]+)=(.*)$" _ "${kv}")
  set(key "${CMAKE_MATCH_1}")
  set(want "${CMAKE_MATCH_2}")
  string(JSON got ERROR_VARIABLE jerr GET "${report}" "${key}")
  # string(JSON) gives booleans as ON/OFF and numbers with 17 digits
  if(want STREQUAL "true")
    set(want ON)
  elseif(want STREQUAL "false")
    set(want OFF)
  endif()
  if(jerr)
    string(APPEND failures "\n  ${key}: not in the report (${jerr})")
  elseif(want MATCHES "^-?[0-9.]+([eE][-+]?[0-9]+)?$" AND got MATCHES "^-?[0-9.]+([eE][-+]?[0-9]+)?$")
    if(NOT got EQUAL want)
      string(APPEND failures "\n  ${key} = ${got}, expected ${want}")
    endif()
  elseif(NOT got STREQUAL want)
    string(APPEND failures "\n  ${key} = ${got}, expected ${want}")
  endif()
endforeach()
foreach(kv IN LISTS AT_LEAST)
  string(REGEX MATCH "^([^=]+)=(.*)$" _ "${kv}")
  set(key "${CMAKE_MATCH_1}")
  set(want "${CMAKE_MATCH_2}")
  string(JSON got ERROR_VARIABLE jerr GET "${report}" "${key}")
  if(jerr)
    string(APPEND failures "\n  ${key}: not in the report (${jerr})")
  elseif(NOT got GREATER_EQUAL want)
    string(APPEND failures "\n  ${key} = ${got}, expected at least ${want}")
  endif()
endforeach()
if(failures)
  message(FATAL_ERROR "browser_check: the self-test report of ${page} is not as expected:${failures}")
endif()
message(STATUS "browser_check: passed")
