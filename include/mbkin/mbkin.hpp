#pragma once
/// \file
/// \brief mbkin: kinematic analysis of multibody systems in absolute coordinates (Haug 1989).
///
/// The umbrella header: bodies, Haug's constraints and joints, drivers and time functions, systems,
/// the linear-algebra policies and the kinematic solver.

#include "version.hpp"
#include "analysis/assembly.hpp"
#include "analysis/monitor.hpp"
#include "analysis/redundancy.hpp"
#include "batch/batch_solver.hpp"
#include "linalg/elimination.hpp"
#include "batch/input.hpp"
#include "body/body.hpp"
#include "body/euler.hpp"
#include "body/kinematics.hpp"
#include "constraints/constraint_base.hpp"
#include "constraints/joints.hpp"
#include "constraints/primitives.hpp"
#include "drivers/drivers.hpp"
#include "time/time_functions.hpp"
#include "linalg/classical_policy.hpp"
#include "linalg/condition.hpp"
#include "linalg/eigen_policy.hpp"
#include "linalg/sparse_policy.hpp"
#include "solvers/kinematic_solver.hpp"
#include "solvers/result.hpp"
#include "system/system.hpp"
