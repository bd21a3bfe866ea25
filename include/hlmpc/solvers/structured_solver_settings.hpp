/// @file
/// Settings of the structured MPC solver, with defaults and units.
#pragma once

#include <cmath>
#include <limits>

#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// Settings of the structured solver. Every field has a default and a unit.
struct StructuredSolverSettings {
  /// Hessian of each Newton step.
  enum class Hessian {
    gauss_newton,  ///< the cost's own Hessian (the dynamics' curvature dropped)
    exact  ///< plus the dynamics' curvature weighted by the costates (finite differences of the
           ///< model's analytic Jacobians), regularised where it is not positive definite
  };
  Hessian hessian = Hessian::exact;  ///< Hessian of the Newton steps
  double exact_hessian_below = 1.0;  ///< KKT residual below which the exact Hessian is used
  /// Once used in a solve, the exact Hessian stays while the KKT residual is below this multiple
  /// of exact_hessian_below: a bold exact step that lifts the residual just above the switch
  /// otherwise hands the solve back to Gauss-Newton, which can creep (docs/mpc.md).
  double exact_hessian_hysteresis = 3.0;
  int max_iterations = 200;  ///< iteration cap (each iteration is one Riccati factorisation)
  double tolerance = 1e-6;   ///< KKT residual for convergence (docs/mpc.md defines its scaling)
  double deadline = std::numeric_limits<double>::infinity();  ///< wall-clock limit per solve [s]
  bool real_time_iteration = false;  ///< one iteration per solve (SQP-RTI), for warm closed loops
  double initial_barrier = 1.0;      ///< cold-start barrier, relative to the cost gradient
  double warm_barrier = 1e-2;        ///< warm-start barrier floor, relative to the cost gradient
  /// Mehrotra's second-order term in each step's corrector; without it the step is the centred
  /// Newton step: a third fewer iterations from a cold start on the benchmark's lane changes,
  /// but slower or no convergence on harder instances (docs/mpc.md).
  bool second_order_correction = true;
  double fraction_to_boundary = 0.995;  ///< how close a step may go to an inequality bound
  int max_line_search = 30;             ///< backtracking steps on the merit function

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require_stopping_criteria(max_iterations, tolerance, deadline);
    detail::require(exact_hessian_hysteresis >= 1, "exact_hessian_hysteresis",
                    exact_hessian_hysteresis, "must be at least 1");
    detail::require(std::isfinite(initial_barrier) && initial_barrier > 0, "initial_barrier",
                    initial_barrier, "must be positive");
    detail::require(std::isfinite(warm_barrier) && warm_barrier > 0, "warm_barrier", warm_barrier,
                    "must be positive");
    detail::require(fraction_to_boundary > 0 && fraction_to_boundary < 1, "fraction_to_boundary",
                    fraction_to_boundary, "must be in (0, 1)");
    detail::require(max_line_search >= 0, "max_line_search", max_line_search,
                    "must be non-negative");
  }
};

}  // namespace hlmpc
