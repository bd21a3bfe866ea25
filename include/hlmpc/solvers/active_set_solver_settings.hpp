/// @file
/// Settings of the active-set SQP solver, with defaults and units.
#pragma once

#include <cmath>
#include <limits>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/solvers/structured_solver_settings.hpp"

namespace hlmpc {

/// Settings of the active-set SQP solver. Every field has a default and a unit.
struct ActiveSetSolverSettings {
  using Hessian = StructuredSolverSettings::Hessian;  ///< Hessian of each SQP step
  /// Start point of a cold solve.
  enum class ColdStart {
    interior_point,  ///< the structured (interior-point) solver's solution, its active bounds
                     ///< fixed: robust, and the same local optimum as the default solver
    active_set       ///< zero inputs, every bound free (slower: the active set grows one bound
                     ///< per recursion)
  };
  ColdStart cold_start = ColdStart::interior_point;  ///< start point of a cold solve
  /// SQP iterations after which a warm solve that has not converged (or one that stalls) restarts
  /// once from the interior-point cold start; 0: never. Not in real-time-iteration mode. Half the
  /// default iteration cap: the moving goal's slow warm solves mostly converge within 30-50
  /// iterations of one recursion each, which costs less than a restart's cold start, and a
  /// start far from the solution still has iterations left after its restart (docs/mpc.md).
  int cold_restart_after = 50;
  /// Centred interior-point steps (without Mehrotra's second-order term) that the cold start
  /// takes first; if they have not converged by then, it starts again with the corrector (the
  /// structured solver's default, up to cold_start_iterations). The centred steps are cheaper and,
  /// on the programs' lane changes, fewer, but on some problems they stall (docs/mpc.md).
  /// 0: the corrector from the start.
  int cold_start_centred_iterations = 40;
  /// Iteration cap of the corrector's interior-point cold start, after which the SQP takes over
  /// from its last iterate: the interior point is only a seed, and on MPC-HE's hard problems
  /// its iterations 100-200 cost more than the SQP saves by them (docs/mpc.md).
  int cold_start_iterations = 100;
  /// Riccati recursions per solve after which it stops with status max_iterations: a bound on
  /// the work of the rare solves whose active set keeps changing.
  int max_recursions = 3000;
  Hessian hessian = Hessian::exact;  ///< Hessian of the SQP steps
  double exact_hessian_below = 1.0;  ///< KKT residual below which the exact Hessian is used
  int max_iterations = 100;          ///< SQP iteration cap (each one linearises the dynamics once)
  double tolerance = 1e-6;           ///< KKT residual for convergence (the structured solver's)
  double deadline = std::numeric_limits<double>::infinity();  ///< wall-clock limit per solve [s]
  bool real_time_iteration = false;  ///< one SQP step per solve, its QP solved exactly (SQP-RTI)
  int max_qp_iterations = 250;       ///< active-set changes per QP before it is cut short
  /// Stiffness of the augmented-Lagrangian term that holds a road bound the QP finds active,
  /// relative to the largest stage Hessian entry.
  double road_stiffness = 1e4;
  int max_line_search = 30;  ///< backtracking steps on the exact-penalty merit

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require_stopping_criteria(max_iterations, tolerance, deadline);
    detail::require(cold_restart_after >= 0, "cold_restart_after", cold_restart_after,
                    "must be non-negative");
    detail::require(cold_start_centred_iterations >= 0, "cold_start_centred_iterations",
                    cold_start_centred_iterations, "must be non-negative");
    detail::require(cold_start_iterations >= 1, "cold_start_iterations", cold_start_iterations,
                    "must be at least 1");
    detail::require(max_recursions >= 1, "max_recursions", max_recursions, "must be at least 1");
    detail::require(max_qp_iterations >= 1, "max_qp_iterations", max_qp_iterations,
                    "must be at least 1");
    detail::require(std::isfinite(road_stiffness) && road_stiffness > 0, "road_stiffness",
                    road_stiffness, "must be positive");
    detail::require(max_line_search >= 0, "max_line_search", max_line_search,
                    "must be non-negative");
    detail::require(!std::isnan(exact_hessian_below), "exact_hessian_below", exact_hessian_below,
                    "must not be NaN");
  }
};

}  // namespace hlmpc
