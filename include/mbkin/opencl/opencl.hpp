#pragma once
/// \file
/// \brief mbkin's OpenCL layer (target mbkin::opencl): device choice, runtime and program cache,
///        the matrix kernels, the tuner, and the policies OpenCLCpu and OpenCLGpu. The device batch
///        comes with <mbkin/opencl/batch.hpp>, its split over devices with <mbkin/opencl/multi_batch.hpp>.

#include "clhpp.hpp"
#include "device.hpp"
#include "error.hpp"
#include "gemm.hpp"
#include <mbkin/opencl/kernel_sources.hpp>  // generated from kernels/*.cl
#include "policy.hpp"
#include "runtime.hpp"
#include "tuner.hpp"
