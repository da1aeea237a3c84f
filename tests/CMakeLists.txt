# mbkin tests. Included from the top-level CMakeLists.txt when MBKIN_BUILD_TESTS.
#
#   tests/<folder>/<name>.test.cpp  -> executable test_<folder>_<name>, Catch2
#                                      test cases registered with label <folder>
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

# ----------------------------------------------------------------------------
# Unit tests: one executable per tests/**/*.test.cpp.
# ----------------------------------------------------------------------------
file(GLOB_RECURSE MBKIN_TEST_SOURCES CONFIGURE_DEPENDS
     RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}"
     "${CMAKE_CURRENT_SOURCE_DIR}/*.test.cpp")
list(SORT MBKIN_TEST_SOURCES)

foreach(rel IN LISTS MBKIN_TEST_SOURCES)
  # rel = e.g. constraints/joints.test.cpp
  string(REGEX REPLACE "\\.test\\.cpp$" "" stem "${rel}")          # constraints/joints
  string(REGEX REPLACE "[^A-Za-z0-9_]" "_" target_suffix "${stem}")
  set(target "test_${target_suffix}")                                 # test_constraints_joints
  if(rel MATCHES "/")
    string(REGEX REPLACE "/.*$" "" label "${rel}")                    # constraints
  else()
    set(label "misc")                                                 # tests/foo.test.cpp
  endif()

  # tests/opencl and tests/gpu need mbkin::opencl; without it they are not built (and say so once)
  set(_needs_opencl OFF)
  if(label STREQUAL "opencl" OR label STREQUAL "gpu")
    set(_needs_opencl ON)
    if(NOT TARGET mbkin::opencl)
      if(NOT _mbkin_opencl_note)
        message(STATUS "mbkin: tests/opencl and tests/gpu are not built (mbkin::opencl is off)")
        set(_mbkin_opencl_note ON)
      endif()
      continue()
    endif()
  endif()

  add_executable(${target} "${rel}")
  target_link_libraries(${target} PRIVATE mbkin::mbkin Catch2::Catch2WithMain)
  if(_needs_opencl)
    target_link_libraries(${target} PRIVATE mbkin::opencl)
  endif()
  target_compile_options(${target} PRIVATE ${MBKIN_TEST_WARNINGS})
  # Lets a test find data files next to it: MBKIN_TESTS_DIR "/path/to/tests".
  target_compile_definitions(${target} PRIVATE
    MBKIN_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # The backhoe tests include the example's model header (examples/backhoe/backhoe_model.hpp).
  if(label STREQUAL "backhoe")
    target_include_directories(${target} PRIVATE "${PROJECT_SOURCE_DIR}/examples/backhoe")
  endif()
  # The prefix keeps CTest names unique when two files use the same TEST_CASE
  # name; run e.g. `ctest -L constraints` or `ctest -R "^constraints/joints/"`.
  if(label STREQUAL "gpu")
    # a GPU test without a GPU device exits with 77: CTest shows it as skipped, not passed
    catch_discover_tests(${target}
      TEST_PREFIX "${stem}/"
      PROPERTIES LABELS "${label}" SKIP_RETURN_CODE 77)
  elseif(label STREQUAL "opencl")
    # hermetic: a tuning file in the user's cache does not change what the tests run
    catch_discover_tests(${target}
      TEST_PREFIX "${stem}/"
      PROPERTIES LABELS "${label}"
                 ENVIRONMENT "MBKIN_OPENCL_TUNING_FILE=${CMAKE_CURRENT_BINARY_DIR}/opencl-tests-no-tuning.tsv")
  else()
    catch_discover_tests(${target}
      TEST_PREFIX "${stem}/"
      PROPERTIES LABELS "${label}")
  endif()
endforeach()

# tests/batch (the batch solvers) and tests/gpu/batch_gpu include the backhoe model; the batch tests
# named *opencl* also run the OpenCL batch path (on PoCL in CI) when mbkin::opencl exists.
file(GLOB _mbkin_batch_tests CONFIGURE_DEPENDS RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/batch"
     "${CMAKE_CURRENT_SOURCE_DIR}/batch/*.test.cpp")
foreach(_f IN LISTS _mbkin_batch_tests)
  string(REGEX REPLACE "\\.test\\.cpp$" "" _s "${_f}")
  target_include_directories(test_batch_${_s} PRIVATE "${PROJECT_SOURCE_DIR}/examples/backhoe")
  if(_s MATCHES "opencl" AND TARGET mbkin::opencl)
    target_link_libraries(test_batch_${_s} PRIVATE mbkin::opencl)
    target_compile_definitions(test_batch_${_s} PRIVATE MBKIN_BATCH_HAVE_OPENCL=1)
  endif()
endforeach()
if(TARGET test_gpu_batch_gpu)
  target_include_directories(test_gpu_batch_gpu PRIVATE "${PROJECT_SOURCE_DIR}/examples/backhoe")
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
# Headers under an opencl/ folder are skipped (they need OpenCL).
# ----------------------------------------------------------------------------
set(_inc "${PROJECT_SOURCE_DIR}/include")
file(GLOB_RECURSE MBKIN_PUBLIC_HEADERS CONFIGURE_DEPENDS
     RELATIVE "${_inc}" "${_inc}/mbkin/*.hpp")
list(FILTER MBKIN_PUBLIC_HEADERS EXCLUDE REGEX "(^|/)opencl/")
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
target_compile_options(header_selfcontained PRIVATE ${MBKIN_TEST_WARNINGS})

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
  target_compile_options(header_selfcontained_opencl PRIVATE ${MBKIN_TEST_WARNINGS})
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
endif()
