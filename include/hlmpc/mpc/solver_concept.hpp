/// @file
/// The contract every MPC solver meets, so that controllers and runners take any of them.
#pragma once

#include <concepts>

#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"
#include "hlmpc/mpc/tracking.hpp"

namespace hlmpc {

/// An MPC solver: built from an MpcProblem, `solve(instance, warm_start)` returns a SolveResult
/// (status, cost, residuals, trajectories); `reset()` forgets the previous solution.
template <class S>
concept Solver = VehicleModel<typename S::Model> &&
    requires(S& s, const MpcInstance<typename S::Model>& in, WarmStart w) {
  { s.solve(in, w) } -> std::convertible_to<const SolveResult<typename S::Model>&>;
  {s.reset()};
  { s.problem() } -> std::convertible_to<const MpcProblem<typename S::Model>&>;
};

}  // namespace hlmpc
