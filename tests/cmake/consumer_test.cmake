# Package consumer test, run as (see tests/CMakeLists.txt)
#   cmake -DMODE=find_package|add_subdirectory|fetchcontent
#         -DMBKIN_SOURCE_DIR=<mbkin source> -DMBKIN_BINARY_DIR=<configured mbkin build>
#         -DCONSUMER_SOURCE_DIR=<tests/package/consumer> -DWORK_DIR=<scratch dir>
#         [-DCONFIG=<build type>] [-DGENERATOR=...] [-DGENERATOR_PLATFORM=...]
#         [-DGENERATOR_TOOLSET=...] [-DMAKE_PROGRAM=...] [-DCXX_COMPILER=...]
#         [-DEIGEN3_DIR=...]
#         -P consumer_test.cmake
# Configures, builds and runs the consumer project in a fresh WORK_DIR.
# In find_package mode it first installs MBKIN_BINARY_DIR into WORK_DIR/prefix.

foreach(var MODE MBKIN_SOURCE_DIR CONSUMER_SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "consumer_test.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT CONFIG)
  set(CONFIG Release)
endif()

function(run_step what)
  list(JOIN ARGN " " cmd_str)
  message(STATUS "[${MODE}] ${what}: ${cmd_str}")
  execute_process(COMMAND ${ARGN}
                  RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out
                  ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR
      "[${MODE}] ${what} FAILED (${rc})\nCommand: ${cmd_str}\nOutput:\n${out}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(build_dir "${WORK_DIR}/build")
string(TOUPPER "${CONFIG}" CONFIG_UPPER)
set(prefix "${WORK_DIR}/prefix")

set(configure_args
  -S "${CONSUMER_SOURCE_DIR}" -B "${build_dir}"
  "-DMBKIN_MODE=${MODE}"
  "-DMBKIN_SOURCE_DIR=${MBKIN_SOURCE_DIR}"
  "-DCMAKE_BUILD_TYPE=${CONFIG}"
  # The consumer tests packaging (targets, include paths, the config file), not the optimizer: at
  # -O0 its two programs compile in a fraction of the time (find_package mode took 32 s at -O3).
  "-DCMAKE_CXX_FLAGS_${CONFIG_UPPER}=-O0"
  # Only find what we installed: no user/system package registry.
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
  -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
if(GENERATOR)
  list(APPEND configure_args -G "${GENERATOR}")
endif()
if(GENERATOR_PLATFORM)
  list(APPEND configure_args -A "${GENERATOR_PLATFORM}")
endif()
if(GENERATOR_TOOLSET)
  list(APPEND configure_args -T "${GENERATOR_TOOLSET}")
endif()
if(MAKE_PROGRAM)
  list(APPEND configure_args "-DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}")
endif()
if(CXX_COMPILER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}")
endif()
if(EIGEN3_DIR)
  list(APPEND configure_args "-DEigen3_DIR=${EIGEN3_DIR}")
endif()

if(MODE STREQUAL "find_package")
  if(NOT MBKIN_BINARY_DIR)
    message(FATAL_ERROR "consumer_test.cmake: find_package mode needs -DMBKIN_BINARY_DIR")
  endif()
  run_step("install mbkin" "${CMAKE_COMMAND}" --install "${MBKIN_BINARY_DIR}"
           --prefix "${prefix}" --config "${CONFIG}")
  foreach(f include/mbkin/mbkin.hpp include/mbkin/version.hpp)
    if(NOT EXISTS "${prefix}/${f}")
      message(FATAL_ERROR "[${MODE}] install did not produce ${prefix}/${f}")
    endif()
  endforeach()
  list(APPEND configure_args "-DCMAKE_PREFIX_PATH=${prefix}")
  list(APPEND configure_args -DMBKIN_CONSUMER_MODEL=ON)
elseif(MODE STREQUAL "add_subdirectory" OR MODE STREQUAL "fetchcontent")
  # nothing to prepare: both use the source tree directly; mbkin::model is only checked to exist
  # (its consumer program is built and run in find_package mode)
  list(APPEND configure_args -DMBKIN_CONSUMER_MODEL=OFF)
else()
  message(FATAL_ERROR "consumer_test.cmake: unknown MODE '${MODE}'")
endif()

if(EXPECT_MODEL)
  list(APPEND configure_args -DMBKIN_CONSUMER_EXPECT_MODEL=ON)  # configure fails without mbkin::model
endif()
run_step("configure consumer" "${CMAKE_COMMAND}" ${configure_args})

# Checks on the consumer's cache.
file(STRINGS "${build_dir}/CMakeCache.txt" cache)
if(MODE STREQUAL "find_package")
  # Must have used the freshly installed package, not some other mbkin.
  string(REGEX MATCH "mbkin_DIR:PATH=([^;]*)" _m "${cache}")
  file(REAL_PATH "${prefix}" real_prefix)
  set(found_dir "${CMAKE_MATCH_1}")
  if(EXISTS "${found_dir}")
    file(REAL_PATH "${found_dir}" found_dir)
  endif()
  string(FIND "${found_dir}" "${real_prefix}/" pos)
  if(NOT pos EQUAL 0)
    message(FATAL_ERROR
      "[${MODE}] mbkin was found in '${found_dir}', not in the install prefix '${real_prefix}'")
  endif()
else()
  # As a subproject, mbkin must not build its tests/examples/benchmarks.
  foreach(opt MBKIN_BUILD_TESTS MBKIN_BUILD_EXAMPLES MBKIN_BUILD_BENCHMARKS)
    if(NOT "${cache}" MATCHES "(^|;)${opt}:BOOL=OFF(;|$)")
      message(FATAL_ERROR "[${MODE}] ${opt} is not OFF in the consumer build")
    endif()
  endforeach()
  foreach(dir tests examples benchmarks)
    foreach(sub "mbkin-build" "_deps/mbkin-build")
      if(EXISTS "${build_dir}/${sub}/${dir}")
        message(FATAL_ERROR "[${MODE}] mbkin's ${dir}/ was configured inside the consumer build")
      endif()
    endforeach()
  endforeach()
endif()

run_step("build consumer" "${CMAKE_COMMAND}" --build "${build_dir}" --config "${CONFIG}")

set(path_file "${build_dir}/consumer_path_${CONFIG}.txt")
if(NOT EXISTS "${path_file}")
  message(FATAL_ERROR "[${MODE}] ${path_file} not found")
endif()
file(READ "${path_file}" exe)
run_step("run consumer" "${exe}")
if(NOT step_output STREQUAL "")
  message("${step_output}")
endif()
# mbkin::model, when the package was built with it (EXPECT_MODEL): its consumer loads the source
# tree's four-bar (in find_package mode, the installed copy) and checks its outputs
if(EXPECT_MODEL AND MODE STREQUAL "find_package")
  set(model_path_file "${build_dir}/model_consumer_path_${CONFIG}.txt")
  if(NOT EXISTS "${model_path_file}")
    message(FATAL_ERROR "[${MODE}] mbkin::model was not found by the consumer (${model_path_file} missing)")
  endif()
  set(model_file "${MBKIN_SOURCE_DIR}/models/fourbar.json")
  if(MODE STREQUAL "find_package")
    foreach(f share/mbkin/models/fourbar.json share/mbkin/schema/mbkin-model.schema.json bin/mbkin)
      if(NOT EXISTS "${prefix}/${f}")
        message(FATAL_ERROR "[${MODE}] install did not produce ${prefix}/${f}")
      endif()
    endforeach()
    set(model_file "${prefix}/share/mbkin/models/fourbar.json")
    run_step("run the installed mbkin" "${prefix}/bin/mbkin" check "${model_file}")
  endif()
  file(READ "${model_path_file}" model_exe)
  run_step("run model consumer" "${model_exe}" "${model_file}")
  message("${step_output}")
endif()
message(STATUS "[${MODE}] OK")
