# A minimal downstream project that uses mbkin the way users do.
#
#   cmake -S tests/package/consumer -B <dir> -DMBKIN_MODE=<mode> [-DMBKIN_SOURCE_DIR=<mbkin checkout>]
#
# MBKIN_MODE:
#   find_package      find_package(mbkin 0.1 CONFIG REQUIRED) (set CMAKE_PREFIX_PATH
#                     to the install prefix)
#   add_subdirectory  add_subdirectory(${MBKIN_SOURCE_DIR} mbkin-build)
#   fetchcontent      FetchContent from the local checkout (no network)
#
# Every *.cpp in this folder is compiled into the executable `consumer`,
# which is linked to mbkin::mbkin. The path of the built executable is written
# to consumer_path_<config>.txt in the build dir for the test driver. When the package has
# mbkin::model, model/main.cpp becomes `model_consumer` (model_consumer_path_<config>.txt).
cmake_minimum_required(VERSION 3.21)
project(mbkin_consumer LANGUAGES CXX)

set(MBKIN_MODE "find_package" CACHE STRING
    "How to get mbkin: find_package, add_subdirectory or fetchcontent")
set_property(CACHE MBKIN_MODE PROPERTY STRINGS find_package add_subdirectory fetchcontent)
get_filename_component(_default_src "${CMAKE_CURRENT_SOURCE_DIR}/../../.." ABSOLUTE)
set(MBKIN_SOURCE_DIR "${_default_src}" CACHE PATH "mbkin source tree")

if(MBKIN_MODE STREQUAL "find_package")
  find_package(mbkin 0.1 CONFIG REQUIRED)
  message(STATUS "consumer: found mbkin ${mbkin_VERSION} in ${mbkin_DIR}")
elseif(MBKIN_MODE STREQUAL "add_subdirectory")
  add_subdirectory("${MBKIN_SOURCE_DIR}" mbkin-build)
elseif(MBKIN_MODE STREQUAL "fetchcontent")
  include(FetchContent)
  FetchContent_Declare(mbkin SOURCE_DIR "${MBKIN_SOURCE_DIR}")
  FetchContent_MakeAvailable(mbkin)
else()
  message(FATAL_ERROR "consumer: unknown MBKIN_MODE '${MBKIN_MODE}'")
endif()

if(NOT TARGET mbkin::mbkin)
  message(FATAL_ERROR "consumer: target mbkin::mbkin is not defined")
endif()

file(GLOB _consumer_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# model/main.cpp: a second program, linked to mbkin::model, when the package has it and
# MBKIN_CONSUMER_MODEL is on (the test driver turns it on in find_package mode only: the program
# compiles the model loader, 20 s, and the installed package is what a model user gets; the other two
# modes check that the target exists)
option(MBKIN_CONSUMER_MODEL "Build model/main.cpp against mbkin::model" ON)
option(MBKIN_CONSUMER_EXPECT_MODEL "Fail unless the package defines mbkin::model" OFF)
if(MBKIN_CONSUMER_EXPECT_MODEL AND NOT TARGET mbkin::model)
  message(FATAL_ERROR "consumer: target mbkin::model is not defined")
endif()
if(TARGET mbkin::model AND MBKIN_CONSUMER_MODEL)
  add_executable(model_consumer model/main.cpp)
  target_link_libraries(model_consumer PRIVATE mbkin::model)
  file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/model_consumer_path_$<CONFIG>.txt"
       CONTENT "$<TARGET_FILE:model_consumer>")
endif()
add_executable(consumer ${_consumer_sources})
target_link_libraries(consumer PRIVATE mbkin::mbkin)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(consumer PRIVATE -Wall -Wextra)
endif()

file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/consumer_path_$<CONFIG>.txt"
     CONTENT "$<TARGET_FILE:consumer>")
