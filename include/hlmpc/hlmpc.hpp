/// @file
/// Umbrella header: everything in hlmpc that needs no optional dependency (IPOPT is separate).
#pragma once

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/core/status.hpp"
#include "hlmpc/core/types.hpp"
#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/models/kinematic_bicycle.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/mpc/solve_result.hpp"
#include "hlmpc/mpc/solver_concept.hpp"
#include "hlmpc/mpc/tracking.hpp"
#include "hlmpc/solvers/nlopt_solver.hpp"
#include "hlmpc/solvers/structured_solver.hpp"
