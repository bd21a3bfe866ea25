/// @file
/// The two MPCs the programs offer: the paper's, whose inputs are bounded but may jump from bound
/// to bound in one stage, and one whose inputs also change no faster than a passenger car's
/// actuators allow (docs/mpc.md, "Input-rate bounds").
#pragma once

#include <string>
#include <string_view>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/name_table.hpp"
#include "hlmpc/mpc/settings.hpp"

namespace hlmpc {

/// Which actuation the MPC assumes.
enum class Actuation {
  paper,        ///< spec §2: input bounds and the rate cost only (the rates are not bounded)
  rate_limited  ///< also a passenger car's jerk and road-wheel steering-rate bounds, and a
                ///< heavier weight on the steering rate
};

/// Jerk bound of the rate-limited MPC [m/s^3], both signs: what a passenger car's brakes and
/// powertrain follow, not a comfort target (everyday driving stays below about 2-3 m/s^3). UN R157
/// models a careful driver's emergency braking with about 12 m/s^3 (1.2 g/s); 10 m/s^3 takes the
/// brake from 0 to -6 m/s^2 in 0.6 s. The 5 m/s^3 of a comfort filter (Autoware's command gate)
/// cost the learned lane change 1-2 points of success (docs/experiments/results-log.md).
inline constexpr double passenger_car_jerk = 10.0;
/// Road-wheel steering-rate bound of the rate-limited MPC [rad/s], both signs: within the
/// 0.3-1.05 rad/s of passenger cars (Autoware's MPC lateral controller bounds the rate to 40-60
/// deg/s, its command gate to 1 rad/s); a 0.1 rad lane-change steer takes 0.2 s at this rate.
inline constexpr double passenger_car_steering_rate = 0.5;
/// Weight of the steering rate in the rate-limited MPC's cost, Q_du of delta [per rad^2 of
/// delta_k - delta_{k-1}], against the paper's 0.1: with the bound alone the optimum rides it
/// (long steering ramps at 0.5 rad/s), and its warm solves then change long chains of active
/// rate bounds one bound per recursion. 1e4 is the smallest power of ten at which the warm
/// solves' p99 stays under 0.5 ms on the tuning instances. A stage at the full rate (0.05 rad)
/// then costs 25, what 2-9 mm of lateral error cost at the learned peak weights (docs/mpc.md).
inline constexpr double passenger_car_steering_rate_weight = 1e4;

/// The names of the actuations: "paper" and "rate-limited".
constexpr NameTable<Actuation, 2> name_table(std::type_identity<Actuation>) {
  return {{{{Actuation::paper, "paper"}, {Actuation::rate_limited, "rate-limited"}}}};
}

/// The name of an actuation: "paper" or "rate-limited".
constexpr std::string_view to_string(Actuation a) {
  return name_of(a);
}

/// Parses "paper" or "rate-limited"; throws hlmpc::invalid_argument naming `field` and the value.
inline Actuation actuation_from_name(std::string_view name, std::string_view field = "mpc") {
  return from_string<Actuation>(name, field);
}

/// `settings` with the input-rate bounds and the steering rate's weight of actuation `a` (inputs
/// a [m/s^2], delta [rad]): for the paper's MPC no bounds and its weight (spec §2); for the
/// rate-limited one a passenger car's jerk and steering rate, and the steering rate's weight
/// above. The rest of the settings, the jerk's weight among them, is kept.
template <VehicleModel M>
requires(M::nu == 2) MpcSettings<M> with_actuation(MpcSettings<M> settings, Actuation a) {
  const MpcSettings<M> paper;
  settings.input_rate_lower = paper.input_rate_lower;
  settings.input_rate_upper = paper.input_rate_upper;
  settings.input_rate_weight(1) = paper.input_rate_weight(1);
  if (a == Actuation::rate_limited) {
    settings.input_rate_lower << -passenger_car_jerk, -passenger_car_steering_rate;
    settings.input_rate_upper << passenger_car_jerk, passenger_car_steering_rate;
    settings.input_rate_weight(1) = passenger_car_steering_rate_weight;
  }
  return settings;
}

}  // namespace hlmpc
