#pragma once
/// \file
/// \brief mbkin's analysis tools, with the core (<mbkin/mbkin.hpp>): assembly from a rough guess and
/// axis-flip detection, redundancy checks and least-squares solves for redundant systems, and the
/// Euler-singularity and lock-up monitor.

#include "mbkin.hpp"
#include "analysis/assembly.hpp"
#include "analysis/monitor.hpp"
#include "analysis/redundancy.hpp"
