/// @file
/// The time-Gaussian tracking term of Eq. 4-5 and the per-solve MPC instance.
#pragma once

#include <cmath>
#include <string>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// The tracking term `(x_k - x_tra)' Q_tra(k) (x_k - x_tra)` with the time-Gaussian weight
/// `Q_tra(k) = weight_max * exp(-gamma (t + k dt - t_tra)^2)` (Eq. 4, spec §2): `t` is the episode
/// time of the solve and `t_tra` absolute episode time, so the window stays where it was put.
template <VehicleModel M>
struct TrackingTerm {
  State<M> reference = State<M>::Zero();   ///< x_tra, world frame
  State<M> weight_max = State<M>::Zero();  ///< diagonal of Q~_max (already scaled, non-negative)
  double t_tra = 0.0;                      ///< tracking time [s], absolute episode time
  double gamma = 1.0;                      ///< decay rate [1/s^2]

  /// Diagonal of Q_tra at absolute time `time` [s].
  State<M> weight_at(double time) const {
    const double s = time - t_tra;
    return weight_max * std::exp(-gamma * s * s);
  }
};

/// What changes from one MPC solve to the next: the measured state, the previous input, the time,
/// the goal and the tracking term.
template <VehicleModel M>
struct MpcInstance {
  State<M> x0 = State<M>::Zero();      ///< x_init, the measured state
  Input<M> u_prev = Input<M>::Zero();  ///< u_{-1}, the input applied at the previous step
  double t = 0.0;                      ///< episode time of this solve [s]
  State<M> x_goal = State<M>::Zero();  ///< x_g
  TrackingTerm<M> tracking;            ///< the learned tracking term
  /// How x_g moves over the horizon, per second: stage k's goal is `x_goal + k dt
  /// goal_velocity`. Zero (the default): the paper's goal, the same at every stage.
  State<M> goal_velocity = State<M>::Zero();

  /// The goal of stage k of a horizon with step dt [s].
  State<M> goal_at(int k, double dt) const {
    if ((goal_velocity.array() == 0).all()) return x_goal;
    return x_goal + (k * dt) * goal_velocity;
  }

  /// Throws hlmpc::invalid_argument when an entry is not finite or a weight is negative.
  void validate() const {
    detail::require_finite_entries(x0, "x0");
    detail::require_finite_entries(u_prev, "u_prev");
    detail::require_finite_entries(x_goal, "x_goal");
    detail::require_finite_entries(goal_velocity, "goal_velocity");
    detail::require_finite_entries(tracking.reference, "tracking.reference");
    detail::require_finite_entries(tracking.weight_max, "tracking.weight_max");
    detail::require(std::isfinite(t), "t", t, "must be finite");
    detail::require(std::isfinite(tracking.t_tra), "tracking.t_tra", tracking.t_tra,
                    "must be finite");
    detail::require(std::isfinite(tracking.gamma) && tracking.gamma > 0, "tracking.gamma",
                    tracking.gamma, "must be positive");
    if ((tracking.weight_max.array() < 0).any()) {
      int i = 0;
      tracking.weight_max.minCoeff(&i);
      throw invalid_argument("tracking.weight_max[" + std::to_string(i) + "] = " +
                             std::to_string(tracking.weight_max(i)) + ": must be non-negative");
    }
  }
};

}  // namespace hlmpc
