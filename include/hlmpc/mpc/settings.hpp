/// @file
/// Settings of the MPC problem (spec §2), with the paper's defaults.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// Settings of the MPC of Eq. 2 for model M. Every field has a default and a unit.
///
/// The input bounds default to `a in [-6, 3] m/s^2, delta in [-0.6, 0.6] rad` for two-input
/// models; `Q_x` defaults to `M::default_state_weight()` where the model offers one, else ones.
template <VehicleModel M>
struct MpcSettings {
  int horizon = 50;                                ///< N, number of stages
  double dt = 0.1;                                 ///< stage length [s]
  State<M> state_weight = default_state_weight();  ///< Q_x (diagonal), goal tracking and terminal
  Input<M> input_weight = Input<M>::Ones();        ///< Q_u (diagonal)
  Input<M> input_rate_weight = Input<M>::Constant(0.1);  ///< Q_du (diagonal), on u_k - u_{k-1}
  Input<M> input_lower = default_input_lower();          ///< lower input bounds
  Input<M> input_upper = default_input_upper();          ///< upper input bounds
  /// Lower bounds on the input rate (u_k - u_{k-1}) / dt [input unit/s], for k = 0 too (against
  /// u_prev); hard constraints. -infinity (the default, the paper's MPC): no limit.
  Input<M> input_rate_lower = Input<M>::Constant(-std::numeric_limits<double>::infinity());
  /// Upper bounds on the input rate [input unit/s]; +infinity (the default): no limit.
  Input<M> input_rate_upper = Input<M>::Constant(std::numeric_limits<double>::infinity());
  double lateral_min = -4.0;  ///< p_y,min, road bound on the lateral position [m], stages 1..N
  double lateral_max = 4.0;   ///< p_y,max [m]
  double road_penalty = 1e5;  ///< exact L1 penalty per metre of road-bound violation per stage
  double gamma = 1.0;         ///< decay rate of the time-Gaussian tracking weight [1/s^2]

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(horizon >= 1 && horizon <= 10000, "horizon", horizon, "must be in [1, 10000]");
    detail::require(std::isfinite(dt) && dt > 0, "dt", dt, "must be positive");
    check_vector(state_weight, "state_weight");
    check_vector(input_weight, "input_weight");
    check_vector(input_rate_weight, "input_rate_weight");
    for (int i = 0; i < M::nu; ++i) {
      const std::string lo = "input_lower[" + std::to_string(i) + "]";
      detail::require(std::isfinite(input_lower(i)), lo.c_str(), input_lower(i), "must be finite");
      detail::require(std::isfinite(input_upper(i)) && input_upper(i) > input_lower(i),
                      ("input_upper[" + std::to_string(i) + "]").c_str(), input_upper(i),
                      "must be finite and above input_lower");
    }
    for (int i = 0; i < M::nu; ++i) {
      // Holding the input must be feasible, so that every state has a feasible plan, and an
      // interior point has an interior: 0 strictly inside the rate range.
      detail::require(input_rate_lower(i) < 0,
                      ("input_rate_lower[" + std::to_string(i) + "]").c_str(), input_rate_lower(i),
                      "must be negative (or -inf: no limit)");
      detail::require(input_rate_upper(i) > 0,
                      ("input_rate_upper[" + std::to_string(i) + "]").c_str(), input_rate_upper(i),
                      "must be positive (or +inf: no limit)");
    }
    detail::require(std::isfinite(lateral_min), "lateral_min", lateral_min, "must be finite");
    detail::require(std::isfinite(lateral_max) && lateral_max > lateral_min, "lateral_max",
                    lateral_max, "must be finite and above lateral_min");
    detail::require(std::isfinite(road_penalty) && road_penalty > 0, "road_penalty", road_penalty,
                    "must be positive");
    detail::require(std::isfinite(gamma) && gamma > 0, "gamma", gamma, "must be positive");
  }

  /// Whether any input rate is limited (a finite rate bound).
  bool has_input_rate_bounds() const {
    return (input_rate_lower.array() > -std::numeric_limits<double>::infinity()).any() ||
           (input_rate_upper.array() < std::numeric_limits<double>::infinity()).any();
  }

  /// The size of input i's rate limits [input unit/s]: upper - lower, or the one finite bound's
  /// size, or +infinity without a limit. Tolerances "on a rate bound" are relative to it.
  double input_rate_range(int i) const {
    const double lo = input_rate_lower(i), hi = input_rate_upper(i);
    if (std::isfinite(lo) && std::isfinite(hi)) return hi - lo;
    if (std::isfinite(hi)) return hi;
    if (std::isfinite(lo)) return -lo;
    return std::numeric_limits<double>::infinity();
  }

  /// The bounds u_k may take after the input `before` (u_{k-1}, or u_prev at k = 0): the input
  /// bounds intersected with the rate bounds. Empty (lower > upper) only when `before` lies
  /// outside the input bounds, further than one stage of the rate bounds can recover.
  Input<M> reachable_lower(const Input<M>& before) const {
    return input_lower.cwiseMax(before + dt * input_rate_lower);
  }
  /// See reachable_lower().
  Input<M> reachable_upper(const Input<M>& before) const {
    return input_upper.cwiseMin(before + dt * input_rate_upper);
  }
  /// `u` projected into the bounds it may take after `before`: into the input bounds alone when
  /// no rate is limited.
  Input<M> project_input(const Input<M>& u, const Input<M>& before) const {
    return u.cwiseMax(reachable_lower(before)).cwiseMin(reachable_upper(before));
  }

  /// Throws hlmpc::invalid_argument when the first input cannot satisfy both its bounds and its
  /// rate bounds from `u_prev` (possible only for a u_prev outside the input bounds).
  void require_reachable(const Input<M>& u_prev) const {
    const Input<M> lo = reachable_lower(u_prev), hi = reachable_upper(u_prev);
    for (int i = 0; i < M::nu; ++i) {
      if (!(lo(i) <= hi(i))) {
        throw invalid_argument("u_prev[" + std::to_string(i) + "] = " + std::to_string(u_prev(i)) +
                               ": the input bounds [" + std::to_string(input_lower(i)) + ", " +
                               std::to_string(input_upper(i)) +
                               "] cannot be reached in one stage at the input-rate bounds [" +
                               std::to_string(input_rate_lower(i)) + ", " +
                               std::to_string(input_rate_upper(i)) + "]/s");
      }
    }
  }

 private:
  static State<M> default_state_weight() {
    if constexpr (requires { M::default_state_weight(); }) {
      return M::default_state_weight();
    } else {
      return State<M>::Ones();
    }
  }
  static Input<M> default_input_lower() {
    if constexpr (M::nu == 2) return Input<M>(-6.0, -0.6);
    return Input<M>::Constant(-1.0);
  }
  static Input<M> default_input_upper() {
    if constexpr (M::nu == 2) return Input<M>(3.0, 0.6);
    return Input<M>::Constant(1.0);
  }
  template <class V>
  static void check_vector(const V& v, const char* name) {
    for (int i = 0; i < v.size(); ++i) {
      const std::string field = std::string(name) + "[" + std::to_string(i) + "]";
      detail::require(std::isfinite(v(i)) && v(i) >= 0, field.c_str(), v(i),
                      "must be finite and non-negative");
    }
  }
};

}  // namespace hlmpc
