# mbkin benchmarks. Included from the top-level CMakeLists.txt when MBKIN_BUILD_BENCHMARKS.
#
#   gemm_opencl        GEMM through mbkin's OpenCL kernels, with CLBlast as the peer when found
#   mbkin_opencl_tune  the OpenCL tuner's command-line front end
#   gemm_cpu           GEMM and GEMV on the host: classical loop, threads, Eigen, OpenBLAS when found
#
# benchmarks/run builds these, runs them and draws the charts (docs/benchmarks.md).
find_package(benchmark QUIET)

# -march for gemm_cpu alone (e.g. native, x86-64-v4): empty means CMake's flags as they are, which
# keeps the default build runnable on any x86-64; benchmarks/run passes native.
set(MBKIN_BENCHMARK_ARCH "" CACHE STRING "-march value for the gemm_cpu benchmark (empty: none)")

if(TARGET mbkin::opencl)
  add_executable(mbkin_opencl_tune opencl_tune.cpp)
  target_link_libraries(mbkin_opencl_tune PRIVATE mbkin::opencl)

  if(benchmark_FOUND)
    add_executable(gemm_opencl gemm_opencl.cpp)
    target_link_libraries(gemm_opencl PRIVATE mbkin::opencl benchmark::benchmark)
    # CLBlast is optional: without it the clblast-* benchmarks are simply not registered
    find_package(CLBlast QUIET)
    if(TARGET clblast)
      target_link_libraries(gemm_opencl PRIVATE clblast)
      target_compile_definitions(gemm_opencl PRIVATE MBKIN_HAVE_CLBLAST=1)
      message(STATUS "mbkin: gemm_opencl compares with CLBlast (${CLBlast_DIR})")
    else()
      find_library(MBKIN_CLBLAST_LIBRARY clblast)
      find_path(MBKIN_CLBLAST_INCLUDE_DIR clblast.h)
      if(MBKIN_CLBLAST_LIBRARY AND MBKIN_CLBLAST_INCLUDE_DIR)
        target_link_libraries(gemm_opencl PRIVATE "${MBKIN_CLBLAST_LIBRARY}")
        target_include_directories(gemm_opencl PRIVATE "${MBKIN_CLBLAST_INCLUDE_DIR}")
        target_compile_definitions(gemm_opencl PRIVATE MBKIN_HAVE_CLBLAST=1)
      else()
        message(STATUS "mbkin: CLBlast not found: gemm_opencl runs without the CLBlast peer")
      endif()
    endif()
  else()
    message(STATUS "mbkin: Google Benchmark not found: gemm_opencl is not built")
  endif()
endif()

# GEMM on the host CPU; OpenBLAS is an optional peer (its cblas.h and openblas_config.h, and the library)
if(benchmark_FOUND)
  find_package(Threads REQUIRED)
  add_executable(gemm_cpu gemm_cpu.cpp)
  target_link_libraries(gemm_cpu PRIVATE mbkin::mbkin benchmark::benchmark Threads::Threads)
  if(MBKIN_BENCHMARK_ARCH)
    # GCC 12's own AVX-512 intrinsics headers warn -Wmaybe-uninitialized in Eigen's kernels (GCC bug 105593)
    target_compile_options(gemm_cpu PRIVATE "-march=${MBKIN_BENCHMARK_ARCH}"
                           $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
    target_compile_definitions(gemm_cpu PRIVATE "MBKIN_BENCHMARK_ARCH=\"-march=${MBKIN_BENCHMARK_ARCH}\"")
  endif()
  find_path(MBKIN_OPENBLAS_INCLUDE_DIR openblas_config.h PATH_SUFFIXES openblas-pthread openblas)
  find_library(MBKIN_OPENBLAS_LIBRARY openblas)
  if(MBKIN_OPENBLAS_INCLUDE_DIR AND MBKIN_OPENBLAS_LIBRARY AND EXISTS "${MBKIN_OPENBLAS_INCLUDE_DIR}/cblas.h")
    target_include_directories(gemm_cpu PRIVATE "${MBKIN_OPENBLAS_INCLUDE_DIR}")
    target_link_libraries(gemm_cpu PRIVATE "${MBKIN_OPENBLAS_LIBRARY}")
    target_compile_definitions(gemm_cpu PRIVATE MBKIN_HAVE_OPENBLAS=1)
    message(STATUS "mbkin: gemm_cpu compares with OpenBLAS (${MBKIN_OPENBLAS_LIBRARY})")
  else()
    message(STATUS "mbkin: OpenBLAS not found: gemm_cpu runs without the OpenBLAS peer")
  endif()
endif()

# The full backhoe kinematic step per policy (the OpenCL ones with mbkin::opencl; needs the
# example's model header).
if(benchmark_FOUND)
  add_executable(backhoe_step backhoe_step.cpp)
  target_link_libraries(backhoe_step PRIVATE mbkin::mbkin benchmark::benchmark)
  target_include_directories(backhoe_step PRIVATE "${PROJECT_SOURCE_DIR}/examples/backhoe")
  # SuiteSparse KLU is an optional peer (Debian: libsuitesparse-dev): without it the step/klu
  # benchmarks are simply not registered
  find_path(MBKIN_KLU_INCLUDE_DIR klu.h PATH_SUFFIXES suitesparse)
  find_library(MBKIN_KLU_LIBRARY klu)
  if(MBKIN_KLU_INCLUDE_DIR AND MBKIN_KLU_LIBRARY)
    target_include_directories(backhoe_step PRIVATE "${MBKIN_KLU_INCLUDE_DIR}")
    target_link_libraries(backhoe_step PRIVATE "${MBKIN_KLU_LIBRARY}")
    target_compile_definitions(backhoe_step PRIVATE MBKIN_HAVE_KLU=1)
    message(STATUS "mbkin: backhoe_step compares with SuiteSparse KLU (${MBKIN_KLU_LIBRARY})")
  else()
    message(STATUS "mbkin: SuiteSparse KLU not found: backhoe_step runs without the KLU peer")
  endif()
  if(TARGET mbkin::opencl)
    target_link_libraries(backhoe_step PRIVATE mbkin::opencl)
    target_compile_definitions(backhoe_step PRIVATE MBKIN_BENCH_OPENCL=1)
  endif()
endif()

# Batched kinematics of the backhoe (issue #8): poses per second against N on every CPU core and,
# when mbkin::opencl exists, on an OpenCL device (a GPU; MBKIN_BATCH_DEVICE=cpu for PoCL).
if(benchmark_FOUND)
  add_executable(batch_kinematics batch_kinematics.cpp)
  target_link_libraries(batch_kinematics PRIVATE mbkin::mbkin benchmark::benchmark)
  target_include_directories(batch_kinematics PRIVATE "${PROJECT_SOURCE_DIR}/examples/backhoe")
  if(TARGET mbkin::opencl)
    target_link_libraries(batch_kinematics PRIVATE mbkin::opencl)
    target_compile_definitions(batch_kinematics PRIVATE MBKIN_BENCH_OPENCL=1)
  endif()
endif()

# The mbkin command against the compiled backhoe example, whole processes (issue 16's figures).
if(benchmark_FOUND AND TARGET mbkin_cli AND TARGET backhoe)
  add_executable(commands commands.cpp)
  target_link_libraries(commands PRIVATE benchmark::benchmark)
  target_compile_definitions(commands PRIVATE "MBKIN_CLI=\"$<TARGET_FILE:mbkin_cli>\""
                             "MBKIN_BACKHOE_EXAMPLE=\"$<TARGET_FILE:backhoe>\"" "MBKIN_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
  add_dependencies(commands mbkin_cli backhoe)
endif()

