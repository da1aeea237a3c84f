# ctest python.install: installs the module alone (component python) into a fresh prefix, as
# `cmake --install build --prefix ~/.local` does, and imports it with that prefix as the
# interpreter's user base, without PYTHONPATH and from a folder without it: the module must be where python3 looks.
# -DBUILD=<build folder> -DPREFIX=<empty folder to make> -DPYTHON=<interpreter>
file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD}" --component python --prefix "${PREFIX}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}${err}")
endif()
set(ENV{PYTHONUSERBASE} "${PREFIX}")
unset(ENV{PYTHONPATH})
execute_process(COMMAND "${PYTHON}" -c "import mbkin, sys; print(mbkin.__file__); sys.exit(not mbkin.__file__.startswith(sys.argv[1]))" "${PREFIX}"
                WORKING_DIRECTORY "${PREFIX}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the installed module was not imported from ${PREFIX} (${rc}):\n${out}${err}")
endif()
message(STATUS "imported ${out}")
