# The backhoe excavator example: target `backhoe`, built to <build>/examples/backhoe/backhoe.
#   cmake --build build -j2 --target backhoe && build/examples/backhoe/backhoe
# writes ./backhoe-out (see docs/backhoe.md). The model lives in backhoe_model.hpp, which the
# tests (tests/backhoe/) and benchmarks include too.
cmake_minimum_required(VERSION 3.21)
project(backhoe LANGUAGES CXX)

if(NOT TARGET mbkin::mbkin)
  find_package(mbkin 0.1 CONFIG REQUIRED)
endif()

add_executable(backhoe main.cpp animation.cpp animation.hpp backhoe_model.hpp)
target_link_libraries(backhoe PRIVATE mbkin::mbkin)
target_include_directories(backhoe PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_features(backhoe PRIVATE cxx_std_17)
if(DEFINED MBKIN_THREE_JS_DIR)  # animation.html's three.js (top-level CMakeLists.txt)
  target_compile_definitions(backhoe PRIVATE "MBKIN_THREE_JS_DIR=\"${MBKIN_THREE_JS_DIR}\"")
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(backhoe PRIVATE -Wall -Wextra -Wpedantic)
endif()
# The sanitizer job builds everything at -O0 and the long-running tests with these flags: its CLI
# checks run the whole cycle and the envelope sweep, 42 s at -O0 with the sanitizers' checks.
if(DEFINED MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION AND NOT MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION STREQUAL "")
  target_compile_options(backhoe PRIVATE ${MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION})
endif()

# Command-line checks (label backhoe), when the mbkin tests are built: a bad option must give exit
# status 2 and a message naming it; a short run must succeed and leave its files. Lists passed to
# the check script are separated by '|' (add_test would split them at ';').
if(DEFINED mbkin_SOURCE_DIR AND MBKIN_BUILD_TESTS AND BUILD_TESTING)
  set(_bh_check "${mbkin_SOURCE_DIR}/tests/backhoe/cli_check.cmake")
  set(_bh_work "${CMAKE_CURRENT_BINARY_DIR}/cli-test")
  find_program(BACKHOE_GNUPLOT gnuplot)
  if(BACKHOE_GNUPLOT)
    set(_bh_pictures "side_view.png|cylinders.png|envelope.png")
    set(_bh_cycle_pictures "|side_view.png|cylinders.png")
  else()
    set(_bh_pictures "")
    set(_bh_cycle_pictures "")
  endif()

  add_test(NAME backhoe/cli/bad_duration
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--duration|-1|--out|${_bh_work}/bad"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=--duration must satisfy 0 < duration"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/unknown_option
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--duration|0.5|--frobnicate"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=unknown option '--frobnicate'"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/bad_policy
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--policy|magic|--duration|0.5|--out|${_bh_work}/bad"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=unknown policy 'magic'"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/short_run
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--duration|0.5|--policy|classical|--step|inverse|--out|${_bh_work}/short"
                   -DEXPECT_EXIT=0
                   "-DEXPECT_REGEX=steps solved +501 "
                   "-DCLEAN_DIR=${_bh_work}/short"
                   "-DEXPECT_FILES=trajectory.csv|bucket_tip.csv|envelope.csv|side_view.dat|plots.gp|mbkin-run.json|${_bh_pictures}"
                   "-DEXPECT_ROWS=trajectory.csv=502|bucket_tip.csv=502"
                   -P "${_bh_check}")
  # --no-studies: the cycle's files only, no envelope
  add_test(NAME backhoe/cli/no_studies
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--duration|0.2|--no-studies|--out|${_bh_work}/cycle"
                   -DEXPECT_EXIT=0
                   "-DEXPECT_REGEX=steps solved +201 .*studies +none \\(--no-studies\\)"
                   "-DCLEAN_DIR=${_bh_work}/cycle"
                   "-DEXPECT_FILES=trajectory.csv|bucket_tip.csv|side_view.dat|plots.gp|mbkin-run.json${_bh_cycle_pictures}"
                   "-DEXPECT_ROWS=trajectory.csv=202|bucket_tip.csv=202"
                   -P "${_bh_check}")
  # Runs that must stop with a clear error (exit status 1): the bucket cylinder driven below the
  # linkage toggle (the steps solved before it left as a partial set, FAILED.txt saying why), and
  # the boom cylinder driven out of its stroke.
  add_test(NAME backhoe/cli/toggle
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--waypoints|${mbkin_SOURCE_DIR}/tests/backhoe/toggle_waypoints.csv|--out|${_bh_work}/toggle"
                   -DEXPECT_EXIT=1
                   "-DEXPECT_REGEX=position analysis failed at t = 0\\.[0-9]+ s: lock-up at t = 0\\.79[0-9]+ s: the mechanism reaches a toggle.*DistanceDriver 'bucket cylinder' \\(body 7 - body 8\\) = 1\\.0767[0-9]* \\(asked .* beyond its reach\\).*solved steps are in .*a partial set"
                   "-DCLEAN_DIR=${_bh_work}/toggle"
                   "-DEXPECT_FILES=FAILED.txt|mbkin-run.json|trajectory.csv|bucket_tip.csv"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/stroke
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--waypoints|${mbkin_SOURCE_DIR}/tests/backhoe/stroke_waypoints.csv|--out|${_bh_work}/stroke"
                   -DEXPECT_EXIT=1
                   "-DEXPECT_REGEX=invalid input.*DistanceDriver 'boom cylinder'.*length 1\\.89[0-9]* m is outside the admissible range \\[1\\.396, 1\\.896\\]"
                   -P "${_bh_check}")
  set_tests_properties(backhoe/cli/bad_duration backhoe/cli/unknown_option backhoe/cli/bad_policy
                       backhoe/cli/short_run backhoe/cli/no_studies backhoe/cli/toggle backhoe/cli/stroke
                       PROPERTIES LABELS backhoe PASS_REGULAR_EXPRESSION "cli_check: passed" TIMEOUT 300)
  # Resource guards (docs/robustness.md): a run beyond --max-memory or --max-output is refused
  # before it starts, stating both estimates; a waypoints file is read with a line and a size limit,
  # so that /dev/zero or a line without end fails at once (hence the short timeouts).
  add_test(NAME backhoe/cli/dt_too_small
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--dt|1e-6|--out|${_bh_work}/huge"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=run of 10000001 steps .* would keep about 1[0-9.]+ GiB in memory \\(limit 2 GiB, --max-memory\\) and write about [0-9.]+ GiB to .* \\(limit 1 GiB, --max-output\\): take a larger --dt or a shorter --duration, or raise the limits \\(--max-memory [0-9]+G, --max-output [0-9]+G; 0 is no limit\\)"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/max_output
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--duration|0.5|--no-studies|--max-output|1M|--out|${_bh_work}/limited"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=run of 501 steps .*write about [0-9.]+ MiB to .*limit 1 MiB, --max-output\\).*raise the limit \\(--max-output 1G; 0 is no limit\\)"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/bad_max_memory
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--max-memory|lots"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=--max-memory needs a byte count such as 4G, 512M or 0 \\(no limit\\), not 'lots'"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/waypoints_dev_zero
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--waypoints|/dev/zero|--out|${_bh_work}/zero"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=--waypoints: /dev/zero line 1: the line is longer than the limit of 64 KiB"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/waypoints_long_line
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--waypoints|${_bh_work}/long_line.csv|--out|${_bh_work}/long"
                   "-DLONG_LINE_FILE=${_bh_work}/long_line.csv"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=--waypoints: .*long_line.csv line 1: the line is longer than the limit of 64 KiB"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/waypoints_big_file
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--waypoints|${_bh_work}/big.csv|--out|${_bh_work}/big"
                   "-DBIG_FILE=${_bh_work}/big.csv"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=--waypoints: .*big.csv line 524289: the file is larger than the limit of 16 MiB"
                   -P "${_bh_check}")
  add_test(NAME backhoe/cli/waypoints_too_many
           COMMAND "${CMAKE_COMMAND}" "-DPROGRAM=$<TARGET_FILE:backhoe>"
                   "-DARGS=--waypoints|${_bh_work}/many.csv|--out|${_bh_work}/many"
                   "-DMANY_WAYPOINTS_FILE=${_bh_work}/many.csv"
                   -DEXPECT_EXIT=2
                   "-DEXPECT_REGEX=--waypoints: .*many.csv line 100001: more waypoints than the limit of 100000"
                   -P "${_bh_check}")
  set_tests_properties(backhoe/cli/dt_too_small backhoe/cli/max_output backhoe/cli/bad_max_memory
                       backhoe/cli/waypoints_dev_zero backhoe/cli/waypoints_long_line backhoe/cli/waypoints_big_file
                       backhoe/cli/waypoints_too_many
                       PROPERTIES LABELS backhoe PASS_REGULAR_EXPRESSION "cli_check: passed" TIMEOUT 10)
endif()
