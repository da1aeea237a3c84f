# mbkin tests. Included from the top-level CMakeLists.txt when MBKIN_BUILD_TESTS.
#
#   tests/<folder>/<name>.test.cpp  -> executable test_<folder> (one per folder,
#                                      see below), Catch2 test cases registered
#                                      as <folder>/<name>/<case>, label <folder>
#   tests/compile_fail/*.fail.cpp   -> must NOT compile; first line
#                                      "// expect: <regex>" (label compile_fail)
#   include/mbkin/**/*.hpp          -> each compiled on its own (target
#                                      header_selfcontained, test
#                                      headers.compile_standalone, label headers)
#   tests/package/consumer/         -> consumer project built via find_package,
#                                      add_subdirectory, FetchContent (label package)

find_package(Catch2 REQUIRED)
include(Catch)

set(MBKIN_TEST_WARNINGS
  $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-Wall -Wextra -Wpedantic -Werror>)
# The test units' optimization in the optimizing configurations (Release, RelWithDebInfo,
# MinSizeRel), after the configuration's own flags: -O1 by default. The tests check results, not
# speed, and at -O3 the optimizer's inlining and vectorization of each unit's many instantiated
# mechanisms is most of the test build (docs/design.md, "Compile time"). The examples and the
# benchmarks keep the configuration's flags: ctest runs the backhoe example as built (-O3 in
# Release). Empty: the configuration's flags alone.
set(MBKIN_TESTS_OPTIMIZATION "-O1" CACHE STRING "Optimization flags of the test units in optimizing configurations (empty: the configuration's own)")
set(MBKIN_TEST_OPTIONS ${MBKIN_TEST_WARNINGS}
  "$<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:${MBKIN_TESTS_OPTIMIZATION}>")
# The folders whose tests run long mechanisms (the backhoe's 10,001-step cycles, which take minutes
# unoptimized under the sanitizers) get MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION in every
# configuration, after all other flags, when it is set: the sanitizer job compiles the tests at -O0,
# which with the sanitizers' checks compiles in a third of the time of -O1, and these folders at -O1.
set(MBKIN_TESTS_LONG_RUNNING_FOLDERS backhoe model runtime CACHE STRING "Test folders that run long mechanisms, a ;-list")
set(MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION "" CACHE STRING "Optimization flags of the long-running test folders in every configuration (empty: as the other folders)")

option(MBKIN_TESTS_PCH "Precompile the headers most tests share (Catch2, mbkin.hpp, Eigen) once for all test executables" ON)
option(MBKIN_HEADER_CHECK "Compile every public header on its own (target header_selfcontained)" ON)
set(MBKIN_TESTS_EXCLUDE "" CACHE STRING "Test folders not to build, a ;-list (e.g. performance)")

# ----------------------------------------------------------------------------
# Unit tests: one executable per folder, test_<folder>, from that folder's *.test.cpp files (one
# translation unit each; a header change rebuilds only the units that include it). The CTest names
# stay "<folder>/<name>/<test case>" and the label "<folder>": each file's test cases are
# discovered on their own through Catch's file-name tags (-# [#<name>.test]).
#
# Executables of their own:
#   performance/*      each file alone (test_performance_<name>): the allocation test replaces
#                      operator new and wraps malloc, which must not see other tests' code;
#   batch/*opencl*     test_batch_opencl: linked to mbkin::opencl, MBKIN_BATCH_HAVE_OPENCL=1, when
#                      that target exists.
# Folders that need mbkin::opencl (opencl/, gpu/) are not built without it; conformance/ links it
# and gets MBKIN_CONFORMANCE_OPENCL=1 when it exists (without it, its device checks exit with 77).
# A test that exits with 77 is reported as skipped (gpu/ and conformance/).
# tests/model links mbkin::model (the model-file loader, nlohmann_json) and is not built without it.
#
# With MBKIN_TESTS_PCH the folders in MBKIN_TESTS_PCH_FOLDERS, whose tests build mechanisms on the
# whole core, share one precompiled header (target mbkin_test_pch, reused by each): Catch2,
# <mbkin/mbkin.hpp> and <Eigen/Dense> are parsed once, not once per file. The other folders'
# tests include a few headers each, which compile faster than the large header loads; folders
# linked to mbkin::opencl have other compile definitions, which a shared header must not see.
# ----------------------------------------------------------------------------
set(MBKIN_TESTS_PCH_FOLDERS analysis backhoe batch core performance runtime solvers system)
file(GLOB_RECURSE MBKIN_TEST_SOURCES CONFIGURE_DEPENDS
     RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}"
     "${CMAKE_CURRENT_SOURCE_DIR}/*.test.cpp")
list(SORT MBKIN_TEST_SOURCES)

# group the sources: group name -> test_<group>, the folder it belongs to
set(_mbkin_test_groups)
foreach(rel IN LISTS MBKIN_TEST_SOURCES)
  # rel = e.g. constraints/joints.test.cpp
  if(rel MATCHES "/")
    string(REGEX REPLACE "/.*$" "" label "${rel}")                    # constraints
  else()
    set(label "misc")                                                 # tests/foo.test.cpp
  endif()
  if(label IN_LIST MBKIN_TESTS_EXCLUDE)
    continue()
  endif()
  # tests/opencl and tests/gpu need mbkin::opencl; without it they are not built (and say so once)
  if((label STREQUAL "opencl" OR label STREQUAL "gpu") AND NOT TARGET mbkin::opencl)
    if(NOT _mbkin_opencl_note)
      message(STATUS "mbkin: tests/opencl and tests/gpu are not built (mbkin::opencl is off)")
      set(_mbkin_opencl_note ON)
    endif()
    continue()
  endif()
  # tests/model needs mbkin::model (nlohmann_json); without it, it is not built (and says so)
  if(label STREQUAL "model" AND NOT TARGET mbkin::model)
    if(NOT _mbkin_model_note)
      message(STATUS "mbkin: tests/model is not built (mbkin::model is off: nlohmann_json not found)")
      set(_mbkin_model_note ON)
    endif()
    continue()
  endif()
  # tests/tools runs the mbkin command; without it (no nlohmann_json, MBKIN_BUILD_TOOLS off) it is not built
  if(label STREQUAL "tools" AND NOT TARGET mbkin_cli)
    if(NOT _mbkin_tools_note)
      message(STATUS "mbkin: tests/tools is not built (the mbkin command is off)")
      set(_mbkin_tools_note ON)
    endif()
    continue()
  endif()
  string(REGEX REPLACE "[^A-Za-z0-9_]" "_" group "${label}")
  get_filename_component(_name "${rel}" NAME)
  if(label STREQUAL "performance")
    string(REGEX REPLACE "\\.test\\.cpp$" "" _stem "${_name}")
    string(REGEX REPLACE "[^A-Za-z0-9_]" "_" _stem "${_stem}")
    set(group "performance_${_stem}")
  elseif(label STREQUAL "batch" AND _name MATCHES "opencl")
    set(group "batch_opencl")
  endif()
  if(NOT group IN_LIST _mbkin_test_groups)
    list(APPEND _mbkin_test_groups "${group}")
    set(_mbkin_group_label_${group} "${label}")
    set(_mbkin_group_sources_${group})
  endif()
  list(APPEND _mbkin_group_sources_${group} "${rel}")
endforeach()

# The shared precompiled header, built once by an object library with the tests' own flags.
if(MBKIN_TESTS_PCH)
  set(_pch_stub "${CMAKE_CURRENT_BINARY_DIR}/mbkin_test_pch.cpp")
  file(CONFIGURE OUTPUT "${_pch_stub}"
       CONTENT "// Generated by tests/CMakeLists.txt - do not edit: builds the tests' precompiled header.\n"
       @ONLY)
  add_library(mbkin_test_pch OBJECT "${_pch_stub}")
  target_link_libraries(mbkin_test_pch PRIVATE mbkin::mbkin Catch2::Catch2)
  target_compile_options(mbkin_test_pch PRIVATE ${MBKIN_TEST_OPTIONS})
  target_compile_definitions(mbkin_test_pch PRIVATE MBKIN_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  target_precompile_headers(mbkin_test_pch PRIVATE
    <catch2/catch.hpp> <mbkin/mbkin.hpp> <Eigen/Dense>
    <algorithm> <cmath> <limits> <string> <vector>)
endif()

set(_mbkin_check_tags "${CMAKE_CURRENT_BINARY_DIR}/check_file_tags.cmake")
file(CONFIGURE OUTPUT "${_mbkin_check_tags}" CONTENT [=[
# Generated by tests/CMakeLists.txt - do not edit. Fails when a test executable has test cases that
# its files' name tags (SPEC) do not reach: those would not be registered with CTest.
cmake_policy(SET CMP0007 NEW)
execute_process(COMMAND "${EXECUTABLE}" --list-test-names-only OUTPUT_VARIABLE all)
execute_process(COMMAND "${EXECUTABLE}" "-#" "${SPEC}" --list-test-names-only OUTPUT_VARIABLE tagged)
if(NOT all STREQUAL tagged)
  string(REPLACE "
" ";" all "${all}")
  string(REPLACE "
" ";" tagged "${tagged}")
  list(REMOVE_ITEM all ${tagged})
  message(FATAL_ERROR "${EXECUTABLE}: test cases outside every file's tag (${SPEC}): ${all}")
endif()
]=] @ONLY)

foreach(group IN LISTS _mbkin_test_groups)
  set(label "${_mbkin_group_label_${group}}")
  set(target "test_${group}")
  add_executable(${target} ${_mbkin_group_sources_${group}})
  target_link_libraries(${target} PRIVATE mbkin::mbkin Catch2::Catch2WithMain)
  target_compile_options(${target} PRIVATE ${MBKIN_TEST_OPTIONS})
  # Lets a test find data files next to it: MBKIN_TESTS_DIR "/path/to/tests".
  target_compile_definitions(${target} PRIVATE MBKIN_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # tests/backhoe, tests/batch, tests/gpu (batch_gpu), tests/model and tests/runtime include the
  # example's model header (examples/backhoe/backhoe_model.hpp) as "backhoe_model.hpp".
  if(label MATCHES "^(backhoe|batch|gpu|model|runtime)$")
    target_include_directories(${target} PRIVATE "${PROJECT_SOURCE_DIR}/examples/backhoe")
  endif()
  if(label STREQUAL "model")
    target_link_libraries(${target} PRIVATE mbkin_model_loader)  # mbkin::model, its loader compiled once
  endif()
  set(_opencl_linked OFF)
  if(label STREQUAL "opencl" OR label STREQUAL "gpu")
    target_link_libraries(${target} PRIVATE mbkin::opencl)
    set(_opencl_linked ON)
  elseif(group STREQUAL "batch_opencl" AND TARGET mbkin::opencl)
    # the batch tests named *opencl* also run the OpenCL batch path (on PoCL in CI)
    target_link_libraries(${target} PRIVATE mbkin::opencl)
    target_compile_definitions(${target} PRIVATE MBKIN_BATCH_HAVE_OPENCL=1)
    set(_opencl_linked ON)
  elseif(label STREQUAL "conformance" AND TARGET mbkin::opencl)
    # the conformance suite's device half compares the generated OpenCL C with the C++ forms
    target_link_libraries(${target} PRIVATE mbkin::opencl)
    target_compile_definitions(${target} PRIVATE MBKIN_CONFORMANCE_OPENCL=1)
    set(_opencl_linked ON)
  endif()
  set(_own_optimization OFF)
  if(NOT MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION STREQUAL "" AND label IN_LIST MBKIN_TESTS_LONG_RUNNING_FOLDERS)
    target_compile_options(${target} PRIVATE ${MBKIN_TESTS_LONG_RUNNING_OPTIMIZATION})
    set(_own_optimization ON)  # a header precompiled with other optimization flags does not fit
  endif()
  if(MBKIN_TESTS_PCH AND NOT _opencl_linked AND NOT _own_optimization AND label IN_LIST MBKIN_TESTS_PCH_FOLDERS)
    target_precompile_headers(${target} REUSE_FROM mbkin_test_pch)
  endif()

  if(label STREQUAL "gpu" OR label STREQUAL "conformance" OR label STREQUAL "tools")
    # a GPU, device-form or device-sweep test without a device of the kind exits with 77: CTest shows it as
    # skipped, not passed
    set(_properties LABELS "${label}" SKIP_RETURN_CODE 77)
  elseif(label STREQUAL "opencl")
    # hermetic: a tuning file in the user's cache does not change what the tests run
    set(_properties LABELS "${label}"
        ENVIRONMENT "MBKIN_OPENCL_TUNING_FILE=${CMAKE_CURRENT_BINARY_DIR}/opencl-tests-no-tuning.tsv")
  else()
    set(_properties LABELS "${label}")
  endif()
  # The prefix keeps CTest names unique when two files use the same TEST_CASE name; run e.g.
  # `ctest -L constraints` or `ctest -R "^constraints/joints/"`. -# tags every test case with its
  # file's name ([#joints.test]), so each file's cases are found and named on their own; hidden
  # cases ([.]) stay out of CTest, as without a test spec.
  set(_all_files_spec)
  foreach(rel IN LISTS _mbkin_group_sources_${group})
    string(REGEX REPLACE "\\.test\\.cpp$" "" stem "${rel}")          # constraints/joints
    get_filename_component(_file_tag "${rel}" NAME_WLE)               # joints.test
    catch_discover_tests(${target}
      TEST_SPEC "-#" "[#${_file_tag}]~[.]"
      TEST_PREFIX "${stem}/"
      PROPERTIES ${_properties})
    if(_all_files_spec)
      string(APPEND _all_files_spec ",")
    endif()
    string(APPEND _all_files_spec "[#${_file_tag}]~[.]")
  endforeach()
  # A test case that no file tag reaches (one written in a header, say) would silently leave CTest:
  # the build fails instead, naming it.
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND "${CMAKE_COMMAND}" "-DEXECUTABLE=$<TARGET_FILE:${target}>" "-DSPEC=${_all_files_spec}"
            -P "${_mbkin_check_tags}"
    VERBATIM)
endforeach()

# tests/tools runs the mbkin command (MBKIN_CLI: its path) and reads what it writes; MBKIN_CLI_OPENCL
# when the command has the OpenCL device batch.
if(TARGET test_tools)
  target_compile_definitions(test_tools PRIVATE "MBKIN_CLI=\"$<TARGET_FILE:mbkin_cli>\"")
  if(TARGET mbkin::opencl)
    target_compile_definitions(test_tools PRIVATE MBKIN_CLI_OPENCL=1)
  endif()
  add_dependencies(test_tools mbkin_cli)
endif()

# The allocation test also counts malloc calls made from its own code: Eigen allocates with malloc,
# not operator new, and being header-only its calls are all in that executable's code.
if(TARGET test_performance_allocation)
  target_link_options(test_performance_allocation PRIVATE
    "LINKER:--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=posix_memalign,--wrap=aligned_alloc")
endif()

# ----------------------------------------------------------------------------
# Header self-containment: every public header must compile on its own (and
# survive being included twice). One generated TU per header:
#     #include <mbkin/foo.hpp>
#     #include <mbkin/foo.hpp>
# The first include proves self-containment, the second the include guard.
# Headers under an opencl/ folder get their own unit, linked to mbkin::opencl, and those under
# model/ one linked to mbkin::model.
# -DMBKIN_HEADER_CHECK=OFF leaves the check out (the sanitizer job: the main
# job already compiles every header this way).
# ----------------------------------------------------------------------------
set(_inc "${PROJECT_SOURCE_DIR}/include")
if(MBKIN_HEADER_CHECK)
  file(GLOB_RECURSE MBKIN_PUBLIC_HEADERS CONFIGURE_DEPENDS
       RELATIVE "${_inc}" "${_inc}/mbkin/*.hpp")
  list(FILTER MBKIN_PUBLIC_HEADERS EXCLUDE REGEX "(^|/)opencl/")
  list(FILTER MBKIN_PUBLIC_HEADERS EXCLUDE REGEX "^mbkin/model/")  # checked below, linked to mbkin::model
  list(SORT MBKIN_PUBLIC_HEADERS)

  set(_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/header_selfcontained")
  set(_header_tus)
  foreach(hdr IN LISTS MBKIN_PUBLIC_HEADERS)
    string(REGEX REPLACE "\\.hpp$" ".cpp" tu "${_gen_dir}/${hdr}")
    # file(CONFIGURE) only rewrites when the content changes (no needless rebuilds).
    file(CONFIGURE OUTPUT "${tu}"
         CONTENT "// Generated by tests/CMakeLists.txt - do not edit.\n#include <${hdr}>\n#include <${hdr}>\n"
         @ONLY)
    list(APPEND _header_tus "${tu}")
  endforeach()

  add_library(header_selfcontained OBJECT ${_header_tus})
  target_link_libraries(header_selfcontained PRIVATE mbkin::mbkin)
  target_compile_options(header_selfcontained PRIVATE ${MBKIN_TEST_OPTIONS})

  # The OpenCL headers get the same check in a unit linked to mbkin::opencl.
  if(TARGET mbkin::opencl)
    file(GLOB_RECURSE MBKIN_OPENCL_HEADERS CONFIGURE_DEPENDS
         RELATIVE "${_inc}" "${_inc}/mbkin/opencl/*.hpp")
    list(APPEND MBKIN_OPENCL_HEADERS "mbkin/opencl/kernel_sources.hpp")  # the generated one
    list(SORT MBKIN_OPENCL_HEADERS)
    set(_opencl_tus)
    foreach(hdr IN LISTS MBKIN_OPENCL_HEADERS)
      string(REGEX REPLACE "\\.hpp$" ".cpp" tu "${_gen_dir}/${hdr}")
      file(CONFIGURE OUTPUT "${tu}"
           CONTENT "// Generated by tests/CMakeLists.txt - do not edit.\n#include <${hdr}>\n#include <${hdr}>\n"
           @ONLY)
      list(APPEND _opencl_tus "${tu}")
    endforeach()
    add_library(header_selfcontained_opencl OBJECT ${_opencl_tus})
    target_link_libraries(header_selfcontained_opencl PRIVATE mbkin::opencl)
    target_compile_options(header_selfcontained_opencl PRIVATE ${MBKIN_TEST_OPTIONS})
  endif()

  # The model-file headers (they need nlohmann_json) get the same check in a unit linked to mbkin::model.
  if(TARGET mbkin::model)
    file(GLOB_RECURSE MBKIN_MODEL_HEADERS CONFIGURE_DEPENDS
         RELATIVE "${_inc}" "${_inc}/mbkin/model/*.hpp")
    list(SORT MBKIN_MODEL_HEADERS)
    set(_model_tus)
    foreach(hdr IN LISTS MBKIN_MODEL_HEADERS)
      string(REGEX REPLACE "\\.hpp$" ".cpp" tu "${_gen_dir}/${hdr}")
      file(CONFIGURE OUTPUT "${tu}"
           CONTENT "// Generated by tests/CMakeLists.txt - do not edit.\n#include <${hdr}>\n#include <${hdr}>\n"
           @ONLY)
      list(APPEND _model_tus "${tu}")
    endforeach()
    # model.hpp as the units that link the loader compiled once see it (MBKIN_MODEL_SEPARATE)
    set(tu "${_gen_dir}/mbkin/model/model_separate.cpp")
    file(CONFIGURE OUTPUT "${tu}"
         CONTENT "// Generated by tests/CMakeLists.txt - do not edit.\n#define MBKIN_MODEL_SEPARATE\n#include <mbkin/model/model.hpp>\n#include <mbkin/model/model.hpp>\n"
         @ONLY)
    list(APPEND _model_tus "${tu}")
    if(_model_tus)
      add_library(header_selfcontained_model OBJECT ${_model_tus})
      target_link_libraries(header_selfcontained_model PRIVATE mbkin::model)
      target_compile_options(header_selfcontained_model PRIVATE ${MBKIN_TEST_OPTIONS})
    endif()
  endif()

  # The target is part of ALL, so a broken header already fails the build; this
  # test only makes the check visible in ctest output (it is a no-op when built).
  get_property(_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
  if(_multi_config)
    add_test(NAME headers.compile_standalone
             COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}"
                     --target header_selfcontained --config $<CONFIG>)
  else()
    add_test(NAME headers.compile_standalone
             COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}"
                     --target header_selfcontained)
  endif()
  set_tests_properties(headers.compile_standalone PROPERTIES LABELS headers)
  if(TARGET header_selfcontained_opencl)
    if(_multi_config)
      add_test(NAME headers.compile_standalone_opencl
               COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}"
                       --target header_selfcontained_opencl --config $<CONFIG>)
    else()
      add_test(NAME headers.compile_standalone_opencl
               COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}"
                       --target header_selfcontained_opencl)
    endif()
    set_tests_properties(headers.compile_standalone_opencl PROPERTIES LABELS "headers;opencl")
  endif()
  if(TARGET header_selfcontained_model)
    if(_multi_config)
      add_test(NAME headers.compile_standalone_model
               COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}"
                       --target header_selfcontained_model --config $<CONFIG>)
    else()
      add_test(NAME headers.compile_standalone_model
               COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}"
                       --target header_selfcontained_model)
    endif()
    set_tests_properties(headers.compile_standalone_model PROPERTIES LABELS "headers;model")
  endif()
endif()

# ----------------------------------------------------------------------------
# Compile-fail tests.
#
#   mbkin_add_compile_fail_test(<name> <source> <regex>)
#
# Registers CTest test <name> that compiles <source> (C++17, -fsyntax-only,
# mbkin + Eigen include dirs) and passes only if the compiler exits non-zero
# AND its output matches <regex> (CMake regex syntax, matched against the
# combined stdout+stderr, diagnostics in the C locale: plain ASCII quotes).
# ----------------------------------------------------------------------------
get_target_property(_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(MBKIN_COMPILE_FAIL_INCLUDES "${_inc}" ${_eigen_includes})

function(mbkin_add_compile_fail_test name source regex)
  get_filename_component(source "${source}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  # The regex travels through a file so that ';', '\' or quotes survive intact.
  set(regex_file "${CMAKE_CURRENT_BINARY_DIR}/compile_fail/${name}.regex")
  file(WRITE "${regex_file}" "${regex}")
  string(REPLACE ";" "|" includes "${MBKIN_COMPILE_FAIL_INCLUDES}")
  add_test(NAME "${name}"
           COMMAND "${CMAKE_COMMAND}"
                   "-DCOMPILER=${CMAKE_CXX_COMPILER}"
                   "-DCOMPILER_ID=${CMAKE_CXX_COMPILER_ID}"
                   "-DSOURCE=${source}"
                   "-DREGEX_FILE=${regex_file}"
                   "-DINCLUDES=${includes}"
                   "-DSYSROOT=${CMAKE_OSX_SYSROOT}"
                   -P "${PROJECT_SOURCE_DIR}/tests/cmake/expect_compile_fail.cmake")
  set_tests_properties("${name}" PROPERTIES
    LABELS compile_fail
    ENVIRONMENT "LC_ALL=C;LANG=C")
  # Re-run CMake when the file (and so its expect: line) changes.
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${source}")
endfunction()

file(GLOB MBKIN_COMPILE_FAIL_SOURCES CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/*.fail.cpp")
list(SORT MBKIN_COMPILE_FAIL_SOURCES)
foreach(src IN LISTS MBKIN_COMPILE_FAIL_SOURCES)
  get_filename_component(fname "${src}" NAME)
  string(REGEX REPLACE "\\.fail\\.cpp$" "" stem "${fname}")
  file(STRINGS "${src}" first_line LIMIT_COUNT 1)
  if(NOT first_line MATCHES "^[ \t]*//[ \t]*expect:[ \t]*(.*[^ \t\r])[ \t\r]*$")
    message(FATAL_ERROR
      "${src}: the first line must be '// expect: <regex>' (the compiler "
      "diagnostic the file is expected to produce). Found: '${first_line}'")
  endif()
  mbkin_add_compile_fail_test("compile_fail.${stem}" "${src}" "${CMAKE_MATCH_1}")
endforeach()

# The JSON Schema against the shipped models and the loader's valid test files (and bad variants it
# must reject): python3 with python3-jsonschema; skipped (77) without the module.
if(TARGET mbkin::model)
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    file(GLOB _mbkin_models CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/models/*.json")
    set(_mbkin_valid_data commented.json overreach.json redundant_fourbar.json spline_table.json toggle.json)
    list(TRANSFORM _mbkin_valid_data PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/model/data/")
    add_test(NAME model.schema
             COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/model/check_schema.py"
                     "${PROJECT_SOURCE_DIR}/schema/mbkin-model.schema.json" ${_mbkin_models} ${_mbkin_valid_data})
    set_tests_properties(model.schema PROPERTIES LABELS model SKIP_RETURN_CODE 77)
  else()
    message(STATUS "mbkin: no python3: the JSON Schema is not checked against the models")
  endif()
endif()

# ----------------------------------------------------------------------------
# Package consumer tests: configure, build and run tests/package/consumer
# against mbkin via find_package (after cmake --install), add_subdirectory and
# FetchContent, each in a fresh directory under the build tree.
# ----------------------------------------------------------------------------
foreach(mode IN ITEMS find_package add_subdirectory fetchcontent)
  add_test(NAME package.${mode}
           COMMAND "${CMAKE_COMMAND}"
                   "-DMODE=${mode}"
                   "-DMBKIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                   "-DMBKIN_BINARY_DIR=${PROJECT_BINARY_DIR}"
                   "-DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package/consumer"
                   "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package/${mode}"
                   "-DCONFIG=$<CONFIG>"
                   "-DGENERATOR=${CMAKE_GENERATOR}"
                   "-DGENERATOR_PLATFORM=${CMAKE_GENERATOR_PLATFORM}"
                   "-DGENERATOR_TOOLSET=${CMAKE_GENERATOR_TOOLSET}"
                   "-DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}"
                   "-DCXX_COMPILER=${CMAKE_CXX_COMPILER}"
                   "-DEIGEN3_DIR=${Eigen3_DIR}"
                   "-DEXPECT_MODEL=$<BOOL:$<TARGET_EXISTS:mbkin_model>>"
                   -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/consumer_test.cmake")
  set_tests_properties(package.${mode} PROPERTIES LABELS package TIMEOUT 600)
endforeach()

# ----------------------------------------------------------------------------
# libFuzzer target (clang only): -DMBKIN_BUILD_FUZZERS=ON builds
# mbkin_fuzz_mechanisms from tests/fuzz/mechanism_fuzzer.cpp with
# -fsanitize=fuzzer,address,undefined. Run it on a copy of the corpus, e.g.
#   mbkin_fuzz_mechanisms -max_total_time=60 /tmp/corpus tests/fuzz/corpus
# (see docs/robustness.md and .ci/run).
# ----------------------------------------------------------------------------
option(MBKIN_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
if(MBKIN_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MBKIN_BUILD_FUZZERS needs clang (libFuzzer); the compiler is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_executable(mbkin_fuzz_mechanisms fuzz/mechanism_fuzzer.cpp)
  target_link_libraries(mbkin_fuzz_mechanisms PRIVATE mbkin::mbkin)
  target_compile_options(mbkin_fuzz_mechanisms PRIVATE ${MBKIN_TEST_WARNINGS}
    -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(mbkin_fuzz_mechanisms PRIVATE -fsanitize=fuzzer,address,undefined)
  # the corpus replayed once (every seed input, no mutation): a fast regression check under ctest
  add_test(NAME fuzz.corpus_replay
           COMMAND mbkin_fuzz_mechanisms -runs=0 "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
  set_tests_properties(fuzz.corpus_replay PROPERTIES LABELS fuzz)
  # the model-file loader's fuzzer (tests/fuzz/model_fuzzer.cpp), when mbkin::model is on
  if(TARGET mbkin::model)
    add_executable(mbkin_fuzz_models fuzz/model_fuzzer.cpp)
    target_link_libraries(mbkin_fuzz_models PRIVATE mbkin::model)
    target_compile_options(mbkin_fuzz_models PRIVATE ${MBKIN_TEST_WARNINGS}
      -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(mbkin_fuzz_models PRIVATE -fsanitize=fuzzer,address,undefined)
    add_test(NAME fuzz.model_corpus_replay
             COMMAND mbkin_fuzz_models -runs=0 "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/model_corpus")
    set_tests_properties(fuzz.model_corpus_replay PROPERTIES LABELS fuzz)
  endif()
endif()

# The viewer in a browser (tests/viewer: animation.html in headless Chromium, label viewer).
add_subdirectory(viewer)
