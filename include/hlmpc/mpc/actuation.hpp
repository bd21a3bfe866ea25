/// @file
/// The two MPCs the programs offer: the paper's, whose inputs are bounded but may jump from bound
/// to bound in one stage, and one whose inputs also change no faster than a passenger car's
/// actuators allow (docs/mpc.md, "Input-rate bounds").
#pragma once

#include <string>
#include <string_view>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/mpc/settings.hpp"

namespace hlmpc {

/// Which actuation the MPC assumes.
enum class Actuation {
  paper,        ///< spec §2: input bounds and the rate cost only (the rates are not bounded)
  rate_limited  ///< also a passenger car's jerk and road-wheel steering-rate bounds
};

/// Jerk bound of the rate-limited MPC [m/s^3], both signs: what a passenger car's brakes and
/// powertrain follow, not a comfort target (everyday driving stays below about 2-3 m/s^3). UN R157
/// models a careful driver's emergency braking with about 12 m/s^3 (1.2 g/s); 10 m/s^3 takes the
/// brake from 0 to -6 m/s^2 in 0.6 s. The 5 m/s^3 of a comfort filter (Autoware's command gate)
/// cost the learned lane change 1-2 points of success (docs/results.md).
inline constexpr double passenger_car_jerk = 10.0;
/// Road-wheel steering-rate bound of the rate-limited MPC [rad/s], both signs: within the
/// 0.3-1.05 rad/s of passenger cars (Autoware's MPC lateral controller bounds the rate to 40-60
/// deg/s, its command gate to 1 rad/s); a 0.1 rad lane-change steer takes 0.2 s at this rate.
inline constexpr double passenger_car_steering_rate = 0.5;

/// The name of an actuation: "paper" or "rate-limited".
inline std::string_view to_string(Actuation a) {
  return a == Actuation::paper ? "paper" : "rate-limited";
}

/// Parses "paper" or "rate-limited"; throws hlmpc::invalid_argument naming `field` and the value.
inline Actuation actuation_from_name(const std::string& name, const char* field = "mpc") {
  if (name == "paper") return Actuation::paper;
  if (name == "rate-limited") return Actuation::rate_limited;
  throw invalid_argument(std::string(field) + " = \"" + name +
                         "\": expected \"paper\" or \"rate-limited\"");
}

/// `settings` with the input-rate bounds of actuation `a`: infinite for the paper's MPC, a
/// passenger car's jerk and steering rate (inputs a [m/s^2], delta [rad]) for the rate-limited
/// one. The rest of the settings is kept.
template <VehicleModel M>
requires(M::nu == 2) MpcSettings<M> with_actuation(MpcSettings<M> settings, Actuation a) {
  const MpcSettings<M> unlimited;
  settings.input_rate_lower = unlimited.input_rate_lower;
  settings.input_rate_upper = unlimited.input_rate_upper;
  if (a == Actuation::rate_limited) {
    settings.input_rate_lower << -passenger_car_jerk, -passenger_car_steering_rate;
    settings.input_rate_upper << passenger_car_jerk, passenger_car_steering_rate;
  }
  return settings;
}

}  // namespace hlmpc
