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
    detail::require(std::isfinite(lateral_min), "lateral_min", lateral_min, "must be finite");
    detail::require(std::isfinite(lateral_max) && lateral_max > lateral_min, "lateral_max",
                    lateral_max, "must be finite and above lateral_min");
    detail::require(std::isfinite(road_penalty) && road_penalty > 0, "road_penalty", road_penalty,
                    "must be positive");
    detail::require(std::isfinite(gamma) && gamma > 0, "gamma", gamma, "must be positive");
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
