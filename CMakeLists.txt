cmake_minimum_required(VERSION 3.21)

project(mbkin
  VERSION 0.1.0
  DESCRIPTION "Header-only C++17 library for kinematic analysis of multibody systems"
  LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ----------------------------------------------------------------------------
# Options. Tests/examples/benchmarks are only built when mbkin is the top-level
# project, i.e. they are OFF automatically for add_subdirectory/FetchContent.
# ----------------------------------------------------------------------------
option(MBKIN_BUILD_TESTS      "Build the mbkin tests"      ${PROJECT_IS_TOP_LEVEL})
option(MBKIN_BUILD_EXAMPLES   "Build the mbkin examples"   ${PROJECT_IS_TOP_LEVEL})
option(MBKIN_BUILD_BENCHMARKS "Build the mbkin benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(MBKIN_INSTALL          "Generate install rules for mbkin" ON)

get_property(_mbkin_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(PROJECT_IS_TOP_LEVEL AND NOT _mbkin_multi_config AND NOT CMAKE_BUILD_TYPE)
  message(STATUS "mbkin: no build type given, defaulting to Release")
  set(CMAKE_BUILD_TYPE Release CACHE STRING
      "Choose the type of build (Debug Release RelWithDebInfo MinSizeRel)" FORCE)
endif()

# ----------------------------------------------------------------------------
# Keep include/mbkin/version.hpp in sync with project(VERSION).
# ----------------------------------------------------------------------------
set(_mbkin_version_header "${PROJECT_SOURCE_DIR}/include/mbkin/version.hpp")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_mbkin_version_header}")
file(STRINGS "${_mbkin_version_header}" _mbkin_version_lines
     REGEX "kVersion(Major|Minor|Patch|String)")
foreach(_part Major Minor Patch)
  string(REGEX MATCH "kVersion${_part}[ \t]*=[ \t]*([0-9]+)" _m "${_mbkin_version_lines}")
  if(NOT _m)
    message(FATAL_ERROR "mbkin: could not find kVersion${_part} in ${_mbkin_version_header}")
  endif()
  set(_mbkin_header_${_part} "${CMAKE_MATCH_1}")
endforeach()
string(REGEX MATCH "kVersionString[ \t]*=[ \t]*\"([^\"]*)\"" _m "${_mbkin_version_lines}")
if(NOT _m)
  message(FATAL_ERROR "mbkin: could not find kVersionString in ${_mbkin_version_header}")
endif()
set(_mbkin_header_String "${CMAKE_MATCH_1}")
set(_mbkin_header_version "${_mbkin_header_Major}.${_mbkin_header_Minor}.${_mbkin_header_Patch}")
if(NOT _mbkin_header_version STREQUAL PROJECT_VERSION
   OR NOT _mbkin_header_String STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR
    "mbkin: version mismatch: project(VERSION ${PROJECT_VERSION}) but "
    "${_mbkin_version_header} has numbers ${_mbkin_header_version} and "
    "kVersionString \"${_mbkin_header_String}\". Update both together.")
endif()

# ----------------------------------------------------------------------------
# The library target.
# ----------------------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(mbkin INTERFACE)
add_library(mbkin::mbkin ALIAS mbkin)
target_compile_features(mbkin INTERFACE cxx_std_17)
target_include_directories(mbkin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mbkin INTERFACE Eigen3::Eigen)

# The viewer (mbkin/io/animation.hpp) embeds three.js into animation.html, read at run time from this
# directory (three.min.js, examples/js/controls/OrbitControls.js): Debian's libjs-three by default.
# The mbkin command and the backhoe example are built with it; $MBKIN_THREE_JS_DIR overrides it.
set(MBKIN_THREE_JS_DIR "/usr/share/javascript/three" CACHE PATH "three.js directory that animation.html embeds (Debian: libjs-three)")
if(NOT EXISTS "${MBKIN_THREE_JS_DIR}/three.min.js")
  message(STATUS "mbkin: three.js not found in ${MBKIN_THREE_JS_DIR} (install libjs-three): animation.html cannot be written until it is")
endif()

# ----------------------------------------------------------------------------
# Optional OpenCL layer: target mbkin::opencl (include/mbkin/opencl/, kernels/*.cl embedded into a
# generated header). On when an OpenCL ICD loader and the C++ bindings (CL/opencl.hpp) are found;
# off leaves the Eigen-only library as it is.
# ----------------------------------------------------------------------------
option(MBKIN_OPENCL "Build the OpenCL policies (mbkin::opencl) when OpenCL is found" ON)
set(MBKIN_HAS_OPENCL OFF)
if(MBKIN_OPENCL)
  find_package(OpenCL QUIET)
  if(OpenCL_FOUND)
    find_path(MBKIN_CLHPP_INCLUDE_DIR CL/opencl.hpp HINTS ${OpenCL_INCLUDE_DIRS})
  endif()
  if(OpenCL_FOUND AND MBKIN_CLHPP_INCLUDE_DIR)
    include("${PROJECT_SOURCE_DIR}/cmake/EmbedKernels.cmake")
    file(GLOB _mbkin_kernels CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/kernels/*.cl")
    list(SORT _mbkin_kernels)
    set(MBKIN_GENERATED_INCLUDE_DIR "${PROJECT_BINARY_DIR}/generated/include")
    mbkin_embed_kernels(
      OUTPUT "${MBKIN_GENERATED_INCLUDE_DIR}/mbkin/opencl/kernel_sources.hpp"
      TEMPLATE "${PROJECT_SOURCE_DIR}/cmake/kernel_sources.hpp.in"
      SOURCES ${_mbkin_kernels})
    add_library(mbkin_opencl INTERFACE)
    add_library(mbkin::opencl ALIAS mbkin_opencl)
    set_target_properties(mbkin_opencl PROPERTIES EXPORT_NAME opencl)
    target_include_directories(mbkin_opencl INTERFACE
      $<BUILD_INTERFACE:${MBKIN_GENERATED_INCLUDE_DIR}>
      $<BUILD_INTERFACE:${MBKIN_CLHPP_INCLUDE_DIR}>)
    target_link_libraries(mbkin_opencl INTERFACE mbkin OpenCL::OpenCL)
    target_compile_definitions(mbkin_opencl INTERFACE
      CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120)
    set(MBKIN_HAS_OPENCL ON)
    message(STATUS "mbkin: OpenCL found (${OpenCL_LIBRARIES}): target mbkin::opencl is on")
  else()
    message(STATUS "mbkin: OpenCL or CL/opencl.hpp not found: target mbkin::opencl is off")
  endif()
endif()

# ----------------------------------------------------------------------------
# Optional model-file layer: target mbkin::model (include/mbkin/model/, mechanisms read from JSON
# files, docs/models.md) and the `mbkin` command (tools/mbkin). On when nlohmann_json is found;
# off leaves the library as it is.
# ----------------------------------------------------------------------------
option(MBKIN_BUILD_TOOLS "Build the mbkin command (tools/mbkin) when nlohmann_json is found" ${PROJECT_IS_TOP_LEVEL})
find_package(nlohmann_json 3.10 QUIET)
if(nlohmann_json_FOUND)
  add_library(mbkin_model INTERFACE)
  add_library(mbkin::model ALIAS mbkin_model)
  set_target_properties(mbkin_model PROPERTIES EXPORT_NAME model)
  target_link_libraries(mbkin_model INTERFACE mbkin nlohmann_json::nlohmann_json)
  message(STATUS "mbkin: nlohmann_json ${nlohmann_json_VERSION} found: target mbkin::model is on")
  # The loader compiled once, for the source tree's own programs and tests (the mbkin command, the
  # Python module, tests/model): each of their units would otherwise compile it (some 6 s of CPU at
  # -O1, 10 s at -O3). Not installed: a user's program stays header-only, or does the same with the
  # macros of include/mbkin/model/model.hpp. Built only where linked.
  add_library(mbkin_model_loader STATIC EXCLUDE_FROM_ALL src/model_loader.cpp)
  target_link_libraries(mbkin_model_loader PUBLIC mbkin_model)
  target_compile_definitions(mbkin_model_loader PUBLIC MBKIN_MODEL_SEPARATE)
  set_target_properties(mbkin_model_loader PROPERTIES POSITION_INDEPENDENT_CODE ON)  # the Python module links it
  target_compile_options(mbkin_model_loader PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-Wall -Wextra -Wpedantic>)
  if(MBKIN_BUILD_TOOLS)
    add_subdirectory(tools/mbkin)
  endif()
else()
  message(STATUS "mbkin: nlohmann_json not found: target mbkin::model and the mbkin command are off")
endif()

# ----------------------------------------------------------------------------
# Optional Python module `mbkin` (python/, docs/python.md): on when mbkin::model is and a Python 3
# with pybind11, numpy and its headers is found; python/CMakeLists.txt says which, once.
# ----------------------------------------------------------------------------
option(MBKIN_PYTHON "Build the Python module (python/) when pybind11 and Python are found" ${PROJECT_IS_TOP_LEVEL})
if(MBKIN_PYTHON)
  if(TARGET mbkin_model)
    add_subdirectory(python)
  else()
    message(STATUS "mbkin: Python module off: it needs mbkin::model (nlohmann_json)")
  endif()
endif()

# ----------------------------------------------------------------------------
# Installation and package config.
# ----------------------------------------------------------------------------
if(MBKIN_INSTALL)
  set(MBKIN_INSTALL_CMAKEDIR "${CMAKE_INSTALL_DATADIR}/cmake/mbkin" CACHE STRING
      "Install destination (relative to the prefix) of mbkinConfig.cmake")
  mark_as_advanced(MBKIN_INSTALL_CMAKEDIR)

  install(DIRECTORY "${PROJECT_SOURCE_DIR}/include/"
          DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
          PATTERN ".*" EXCLUDE
          PATTERN "*~" EXCLUDE)
  install(TARGETS mbkin EXPORT mbkinTargets)
  install(EXPORT mbkinTargets
          NAMESPACE mbkin::
          FILE mbkinTargets.cmake
          DESTINATION "${MBKIN_INSTALL_CMAKEDIR}")

  if(MBKIN_HAS_OPENCL)
    install(FILES "${MBKIN_GENERATED_INCLUDE_DIR}/mbkin/opencl/kernel_sources.hpp"
            DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/mbkin/opencl")
    # a separate export set: consumers without OpenCL still find mbkin::mbkin
    install(TARGETS mbkin_opencl EXPORT mbkinOpenCLTargets)
    install(EXPORT mbkinOpenCLTargets
            NAMESPACE mbkin::
            FILE mbkinOpenCLTargets.cmake
            DESTINATION "${MBKIN_INSTALL_CMAKEDIR}")
  endif()

  if(TARGET mbkin_model)
    # mbkin::model (a separate export set: found when nlohmann_json is found by the consumer too), the
    # schema and the shipped models for editors and the mbkin command
    install(TARGETS mbkin_model EXPORT mbkinModelTargets)
    install(EXPORT mbkinModelTargets
            NAMESPACE mbkin::
            FILE mbkinModelTargets.cmake
            DESTINATION "${MBKIN_INSTALL_CMAKEDIR}")
    install(FILES "${PROJECT_SOURCE_DIR}/schema/mbkin-model.schema.json"
            DESTINATION "${CMAKE_INSTALL_DATADIR}/mbkin/schema")
    install(DIRECTORY "${PROJECT_SOURCE_DIR}/models/"
            DESTINATION "${CMAKE_INSTALL_DATADIR}/mbkin/models")
  endif()

  configure_package_config_file(
    "${PROJECT_SOURCE_DIR}/cmake/mbkinConfig.cmake.in"
    "${PROJECT_BINARY_DIR}/mbkinConfig.cmake"
    INSTALL_DESTINATION "${MBKIN_INSTALL_CMAKEDIR}")
  write_basic_package_version_file(
    "${PROJECT_BINARY_DIR}/mbkinConfigVersion.cmake"
    VERSION "${PROJECT_VERSION}"
    COMPATIBILITY SameMajorVersion
    ARCH_INDEPENDENT)
  install(FILES
            "${PROJECT_BINARY_DIR}/mbkinConfig.cmake"
            "${PROJECT_BINARY_DIR}/mbkinConfigVersion.cmake"
          DESTINATION "${MBKIN_INSTALL_CMAKEDIR}")
  install(FILES "${PROJECT_SOURCE_DIR}/LICENSE"
          DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/mbkin"
          OPTIONAL)
endif()

# ----------------------------------------------------------------------------
# Tests, examples, benchmarks.
# ----------------------------------------------------------------------------
if(MBKIN_BUILD_TESTS)
  include(CTest)   # calls enable_testing() (BUILD_TESTING defaults to ON)
  enable_testing()
  add_subdirectory(tests)
endif()

if(MBKIN_BUILD_EXAMPLES AND EXISTS "${PROJECT_SOURCE_DIR}/examples/CMakeLists.txt")
  add_subdirectory(examples)
endif()

if(MBKIN_BUILD_BENCHMARKS AND EXISTS "${PROJECT_SOURCE_DIR}/benchmarks/CMakeLists.txt")
  add_subdirectory(benchmarks)
endif()
