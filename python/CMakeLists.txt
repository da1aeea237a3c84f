# The Python module `mbkin` (mbkin_python.cpp, docs/python.md), built with pybind11. Included from
# the top-level CMakeLists.txt when MBKIN_PYTHON is on and mbkin::model is. Off, with one line in
# CMake's output saying why, when no Python 3 with pybind11, numpy and its headers is found.

# The interpreter: the one given (-DPython3_EXECUTABLE=...), else the first of python3 on PATH and
# /usr/bin/python3 that imports pybind11 and numpy (a pyenv or conda python3 on PATH often has
# neither, while Debian's python3-pybind11 and python3-numpy are for /usr/bin/python3).
set(_mbkin_py_why "")
if(NOT Python3_EXECUTABLE)
  find_program(_mbkin_py_on_path NAMES python3 NO_CACHE)
  set(_mbkin_py_tried "")
  foreach(_py IN ITEMS "${_mbkin_py_on_path}" /usr/bin/python3)
    if(_py AND EXISTS "${_py}")
      execute_process(COMMAND "${_py}" -c "import pybind11, numpy; print(pybind11.get_cmake_dir())"
                      RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
      if(_rc EQUAL 0)
        set(Python3_EXECUTABLE "${_py}" CACHE FILEPATH "The Python 3 interpreter the mbkin module is built for")
        break()
      endif()
      list(APPEND _mbkin_py_tried "${_py}")
    endif()
  endforeach()
  if(NOT Python3_EXECUTABLE)
    string(REPLACE ";" ", " _mbkin_py_tried "${_mbkin_py_tried}")
    set(_mbkin_py_why "no python3 that imports pybind11 and numpy (tried: ${_mbkin_py_tried}; apt-get install python3-pybind11 python3-numpy python3-dev)")
  endif()
endif()
if(NOT _mbkin_py_why)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pybind11, numpy; print(pybind11.get_cmake_dir())"
                  RESULT_VARIABLE _rc OUTPUT_VARIABLE _mbkin_pybind11_dir ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _rc EQUAL 0)
    set(_mbkin_py_why "${Python3_EXECUTABLE} does not import pybind11 and numpy")
  endif()
endif()
if(NOT _mbkin_py_why)
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(NOT Python3_Development.Module_FOUND)
    set(_mbkin_py_why "no Python headers for ${Python3_EXECUTABLE} (apt-get install python3-dev)")
  endif()
endif()
if(NOT _mbkin_py_why)
  # after FindPython3, pybind11 uses its interpreter and headers (pybind11's "new" mode)
  find_package(pybind11 2.6 CONFIG QUIET HINTS "${_mbkin_pybind11_dir}")
  if(NOT pybind11_FOUND)
    set(_mbkin_py_why "pybind11's CMake package not found (apt-get install python3-pybind11)")
  endif()
endif()
if(_mbkin_py_why)
  message(STATUS "mbkin: Python module off: ${_mbkin_py_why}")
  return()
endif()

# NO_EXTRAS: no link-time optimization and no stripping, which only lengthen the build here. -O3, the
# library's Release level, by default: at -O2 the module's simulation took 1.39x the C++ Release
# program's time (issue 19 asks for 1.2x) for 5 s less of CPU at compile (docs/python.md, "Speed").
set(MBKIN_PYTHON_OPTIMIZATION "-O3" CACHE STRING "Optimization flags of the Python module in optimizing configurations")
find_package(Threads REQUIRED)
pybind11_add_module(mbkin_python MODULE NO_EXTRAS mbkin_python.cpp)
set_target_properties(mbkin_python PROPERTIES OUTPUT_NAME mbkin LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(mbkin_python PRIVATE mbkin_model_loader)  # mbkin::model, its loader compiled once
# Model.sweep(device="opencl"): the OpenCL device batch of `mbkin sweep`, its object
# (tools/mbkin/sweep_opencl.cpp, compiled once for both), when the command is built with OpenCL
if(TARGET mbkin_sweep_opencl)
  target_link_libraries(mbkin_python PRIVATE mbkin_sweep_opencl mbkin::opencl)
  target_compile_definitions(mbkin_python PRIVATE MBKIN_PYTHON_OPENCL)
  set(_mbkin_py_opencl "with the OpenCL device batch")
else()
  set(_mbkin_py_opencl "without OpenCL (mbkin::opencl off, or the mbkin command not built: Model.sweep(device=\"opencl\") raises)")
endif()
target_compile_options(mbkin_python PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-Wall -Wextra>
  "$<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:${MBKIN_PYTHON_OPTIMIZATION}>")

# The C++ side of benchmarks/python_bench.py: the module's simulate and sweep without Python, with
# the module's flags. Not part of the default build (the script builds it).
add_executable(mbkin_python_baseline EXCLUDE_FROM_ALL "${PROJECT_SOURCE_DIR}/benchmarks/python_baseline.cpp")
target_include_directories(mbkin_python_baseline PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(mbkin_python_baseline PRIVATE mbkin::model Threads::Threads)
target_compile_options(mbkin_python_baseline PRIVATE
  "$<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:${MBKIN_PYTHON_OPTIMIZATION}>")
set_target_properties(mbkin_python_baseline PROPERTIES OUTPUT_NAME python_baseline)
# ... and the same program with the configuration's own flags (-O3 in Release), as a C++ user of the
# library builds it: what the module's -O2 costs
add_executable(mbkin_python_baseline_release EXCLUDE_FROM_ALL "${PROJECT_SOURCE_DIR}/benchmarks/python_baseline.cpp")
target_include_directories(mbkin_python_baseline_release PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(mbkin_python_baseline_release PRIVATE mbkin::model Threads::Threads)
set_target_properties(mbkin_python_baseline_release PROPERTIES OUTPUT_NAME python_baseline_release)

# Installed where the interpreter looks for modules under the prefix given at install time
# (`cmake --install build --prefix ~/.local` included; python/site_dir.py): for Debian's python3
# and /usr/local that is lib/python3.X/dist-packages, for any other prefix (~/.local, /opt/mbkin)
# lib/python3.X/site-packages (the user site under ~/.local). MBKIN_PYTHON_INSTALL_DIR (relative to
# the prefix) sets another. Component python: `cmake --install build --component python` installs
# the module alone.
set(MBKIN_PYTHON_INSTALL_DIR "" CACHE STRING "Where the Python module is installed, relative to the prefix (empty: where the interpreter looks)")
if(MBKIN_INSTALL)
  install(CODE "
    set(_site \"${MBKIN_PYTHON_INSTALL_DIR}\")
    if(NOT _site)
      execute_process(COMMAND \"${Python3_EXECUTABLE}\" \"${CMAKE_CURRENT_SOURCE_DIR}/site_dir.py\" \"\${CMAKE_INSTALL_PREFIX}\"
                      OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
      if(NOT _rc EQUAL 0 OR NOT _site)
        message(FATAL_ERROR \"mbkin: cannot ask ${Python3_EXECUTABLE} where its modules go under \${CMAKE_INSTALL_PREFIX}\")
      endif()
    endif()
    file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/\${_site}\" TYPE MODULE FILES \"$<TARGET_FILE:mbkin_python>\")
  " COMPONENT python)
endif()

# The tests (label python): pytest with the interpreter the module is built for, the module found
# through PYTHONPATH in this build folder; the `mbkin` command of the same build is the C++ side
# of the comparisons (MBKIN_CLI).
set(_mbkin_py_tests "")
if(MBKIN_BUILD_TESTS)
  enable_testing()  # this directory is read before the top level's include(CTest)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(_env "PYTHONPATH=$<TARGET_FILE_DIR:mbkin_python>" "MBKIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
             "PYTHONDONTWRITEBYTECODE=1")
    if(TARGET mbkin_cli)
      list(APPEND _env "MBKIN_CLI=$<TARGET_FILE:mbkin_cli>")
    endif()
    add_test(NAME python.pytest
             COMMAND "${Python3_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests"
             WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
    set_tests_properties(python.pytest PROPERTIES LABELS python ENVIRONMENT "${_env}" TIMEOUT 300)
    set(_mbkin_py_tests "; tests: python.pytest")
    if(MBKIN_INSTALL)
      add_test(NAME python.install
               COMMAND "${CMAKE_COMMAND}" "-DBUILD=${PROJECT_BINARY_DIR}" "-DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-test"
                       "-DPYTHON=${Python3_EXECUTABLE}" -P "${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake")
      set_tests_properties(python.install PROPERTIES LABELS python)
      set(_mbkin_py_tests "; tests: python.pytest, python.install")
    endif()
  else()
    set(_mbkin_py_tests "; no pytest for ${Python3_EXECUTABLE}, so no Python tests (apt-get install python3-pytest)")
  endif()
endif()
message(STATUS "mbkin: Python module on: ${Python3_EXECUTABLE} (Python ${Python3_VERSION}, pybind11 ${pybind11_VERSION}), ${_mbkin_py_opencl}, installed where it looks under the prefix${_mbkin_py_tests}")
