#pragma once
/// \file
/// \brief mbkin's CPU batch solver, with the core (<mbkin/mbkin.hpp>): many independent solves of one
/// system type (times, per-item inputs, geometry variants) on every core. The OpenCL batch is
/// <mbkin/opencl/batch.hpp> (target mbkin::opencl).

#include "mbkin.hpp"
#include "batch/batch_solver.hpp"
#include "batch/samples.hpp"
