#pragma once
/// \file
/// \brief mbkin: kinematic analysis of multibody systems in absolute coordinates (Haug 1989).
///
/// The core umbrella header: bodies, Haug's constraints and joints, drivers and time functions,
/// systems, the linear-algebra policies and the kinematic solver. The tools built on the core have
/// umbrella headers of their own, so that a program that only solves a mechanism does not compile
/// them: <mbkin/analysis.hpp> (assembly, redundancy and least squares, the singularity monitor) and
/// <mbkin/batch.hpp> (the CPU batch solver and its per-item inputs). The OpenCL layer is
/// <mbkin/opencl/opencl.hpp> (target mbkin::opencl).

#include "version.hpp"
#include "core/error.hpp"
#include "body/body.hpp"
#include "body/euler.hpp"
#include "body/kinematics.hpp"
#include "constraints/constraint_base.hpp"
#include "constraints/joints.hpp"
#include "constraints/primitives.hpp"
#include "drivers/drivers.hpp"
#include "time/input.hpp"
#include "time/time_functions.hpp"
#include "linalg/classical_policy.hpp"
#include "linalg/condition.hpp"
#include "linalg/eigen_policy.hpp"
#include "linalg/sparse_policy.hpp"
#include "solvers/kinematic_solver.hpp"
#include "solvers/result.hpp"
#include "system/system.hpp"
