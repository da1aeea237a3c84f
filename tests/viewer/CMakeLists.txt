# The viewer (mbkin/io/animation.hpp) tested in a real browser (label viewer): a producer writes
# animation.html, headless Chromium loads it from disk with #selftest, and the page's report must
# hold the frame and body counts, a canvas that is not blank, two timeline positions that render
# differently and, for a failed run, the failure marker (docs/viewer.md). Without Chromium or
# three.js the tests exit with 77 and CTest shows them as skipped, not passed.
find_program(MBKIN_CHROMIUM NAMES chromium chromium-browser google-chrome-stable google-chrome
             DOC "the browser the viewer tests run headless (Debian: chromium)")
set(_browser "${MBKIN_CHROMIUM}")
if(NOT MBKIN_CHROMIUM)
  set(_browser chromium)  # looked up again when the test runs; skipped if still missing
  message(STATUS "mbkin: chromium not found: the viewer's browser tests will be skipped (install Debian's chromium)")
endif()
set(_check "${CMAKE_CURRENT_SOURCE_DIR}/browser_check.sh" "${_browser}" "${MBKIN_THREE_JS_DIR}" "${CMAKE_COMMAND}")
set(_script "${CMAKE_CURRENT_SOURCE_DIR}/browser_check.cmake")
set(_work "${CMAKE_CURRENT_BINARY_DIR}/work")

function(mbkin_viewer_test name)
  cmake_parse_arguments(V "" "PROGRAM;ARGS;EXIT;OUT;EXPECT;AT_LEAST;MATCH" "" ${ARGN})
  add_test(NAME viewer/${name}
           COMMAND sh ${_check} "-DPROGRAM=${V_PROGRAM}" "-DARGS=${V_ARGS}" "-DEXPECT_EXIT=${V_EXIT}"
                   "-DOUT=${V_OUT}" "-DEXPECT=${V_EXPECT}" "-DAT_LEAST=${V_AT_LEAST}" "-DMATCH=${V_MATCH}"
                   -P "${_script}")
  set_tests_properties(viewer/${name} PROPERTIES LABELS viewer SKIP_RETURN_CODE 77 TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "browser_check: passed")
endfunction()

# (a) the backhoe example's page: 2 s of the digging cycle at 1 ms, 121 frames (60 a second)
if(MBKIN_BUILD_EXAMPLES AND EXISTS "${PROJECT_SOURCE_DIR}/examples/backhoe/CMakeLists.txt")
  mbkin_viewer_test(backhoe
    PROGRAM "$<TARGET_FILE:backhoe>" ARGS "--duration|2|--no-studies|--out|${_work}/backhoe" EXIT 0
    OUT "${_work}/backhoe"
    EXPECT "ok=true|webgl=true|viewsDrawn=true|playOk=true|frames=121|bodies=11|steps=2001|plots=3|traces=1|failed=false|failureMarker=false"
    AT_LEAST "nonBlankPixels=2000|changedPixels=500")
endif()
if(TARGET mbkin_cli)
  # (b) a failed run's partial set: the slider-crank driven beyond its reach fails at t = 0.51 s;
  # the page shows the 51 steps solved and marks the failure with its message
  mbkin_viewer_test(failed_run
    PROGRAM "$<TARGET_FILE:mbkin_cli>"
    ARGS "simulate|${PROJECT_SOURCE_DIR}/tests/model/data/overreach.json|--t1|1|--dt|0.01|--html|--out|${_work}/failed"
    EXIT 1 OUT "${_work}/failed" MATCH "hold the 51 step\\(s\\) solved before it"
    EXPECT "ok=true|webgl=true|viewsDrawn=true|playOk=true|bodies=3|steps=51|failed=true|failureMarker=true|failureTime=0.51"
    AT_LEAST "frames=20|nonBlankPixels=2000|changedPixels=100")
  # --html without three.js: refused before the run (status 2), naming the path and the package
  add_test(NAME viewer/no_three_js
           COMMAND "${CMAKE_COMMAND}" -E env "MBKIN_THREE_JS_DIR=${_work}/no-three-js"
                   "${CMAKE_COMMAND}" "-DEXE=$<TARGET_FILE:mbkin_cli>" -DARG1=simulate
                   "-DARG2=${PROJECT_SOURCE_DIR}/models/fourbar.json" -DARG3=--t1 -DARG4=0.1 -DARG5=--dt
                   -DARG6=0.01 -DARG7=--html -DARG8=--out "-DARG9=${_work}/no-three" -DEXPECT=2
                   "-DMATCH=--html: cannot read three.js from .*no-three-js/three.min.js \\(No such file or directory\\): install Debian's package libjs-three"
                   -P "${CMAKE_BINARY_DIR}/tools/mbkin/expect_exit.cmake")
  set_tests_properties(viewer/no_three_js PROPERTIES LABELS viewer)
endif()
