/// @file
/// The result every MPC solver returns.
#pragma once

#include <cmath>
#include <string>

#include "hlmpc/core/status.hpp"
#include "hlmpc/core/types.hpp"

namespace hlmpc {

/// How a start point for a solve is chosen.
enum class WarmStart {
  cold,     ///< zero inputs (projected into the bounds), states rolled out from x0
  shifted,  ///< the previous solution shifted by one stage (closed loop, one step later)
  previous  ///< the previous solution as it is (the same problem re-solved or perturbed)
};

/// Outcome of one MPC solve. Trajectories are always dynamically consistent rollouts of `u`
/// from `x0`, whatever the status, so that a caller can decide what to do with a partial result.
template <class M>
struct SolveResult {
  Status status = Status::failed;     ///< how the solve ended
  int iterations = 0;                 ///< solver iterations
  double cost = NAN;                  ///< J of Eq. 2 at (x, u) plus the road-bound penalty
  double kkt_residual = NAN;          ///< first-order residual (docs/mpc.md defines it)
  double constraint_violation = NAN;  ///< largest road-bound violation over stages 1..N [m]
  double solve_time = 0.0;            ///< wall-clock time of the solve [s]
  std::string message;                ///< why it failed or stopped early; empty when converged
  StateTrajectory<M> x;               ///< states x_0..x_N (nx x (N + 1))
  InputTrajectory<M> u;               ///< inputs u_0..u_{N-1} (nu x N)

  /// True when the trajectories are finite and may be applied (converged, or stopped early at an
  /// iterate, which is always within the input bounds).
  bool usable() const {
    return status != Status::failed && u.size() > 0 && x.allFinite() && u.allFinite() &&
           std::isfinite(cost);
  }
};

}  // namespace hlmpc
