/// @file
/// Tyres whose forces saturate at the road's friction, for the dynamic bicycle's plant: each
/// axle's lateral force is its linear force `k alpha` clipped to what the friction ellipse leaves
/// beside the longitudinal force, `sqrt((mu F_z)^2 - F_x^2)`. The plant steps Ge et al.'s stable
/// discrete model with each axle's secant stiffness, `k` scaled by the clipped share, so the
/// step stays as stable as the linear one and equals it, to the bit, while no tyre saturates.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include "hlmpc/models/dynamic_bicycle.hpp"

namespace hlmpc {

/// Standard gravity [m/s^2].
inline constexpr double standard_gravity = 9.80665;

/// The dynamic bicycle's axle stiffnesses (k_f, k_r) [N/rad, negative] that make its linear
/// lateral forces at state `x` and steering `delta` those of friction-limited tyres on a road of
/// friction coefficient `mu`, with the longitudinal acceleration `a` [m/s^2] using part of the
/// friction. The static axle loads are `m g l_r / L` and `m g l_f / L`, and the longitudinal
/// force is shared in their proportion. Below 0.1 m/s the slip angles are not defined and the
/// linear stiffnesses are returned.
inline std::pair<double, double> friction_limited_stiffness(const DynamicBicycleParams& p,
                                                            const Eigen::Matrix<double, 6, 1>& x,
                                                            double a, double delta, double mu) {
  const double vx = x(3), vy = x(4), omega = x(5);
  if (!(vx > 0.1) || std::isinf(mu)) return {p.kf, p.kr};
  // What the friction ellipse leaves for the lateral force, as a share of mu F_z (the same for
  // both axles when F_x is shared in the load's proportion).
  const double longitudinal = std::min(std::abs(a) / (mu * standard_gravity), 1.0);
  const double lateral_share = std::sqrt(1.0 - longitudinal * longitudinal);
  const double wheelbase = p.lf + p.lr;
  const double front_capacity = lateral_share * mu * p.mass * standard_gravity * p.lr / wheelbase;
  const double rear_capacity = lateral_share * mu * p.mass * standard_gravity * p.lf / wheelbase;
  const double front_force = std::abs(p.kf * ((vy + p.lf * omega) / vx - delta));
  const double rear_force = std::abs(p.kr * ((vy - p.lr * omega) / vx));
  const auto secant = [](double k, double force, double capacity) {
    // A floor keeps the stiffness negative, so that the stable step's denominators stay positive.
    return force > capacity ? k * std::max(capacity / force, 1e-6) : k;
  };
  return {secant(p.kf, front_force, front_capacity), secant(p.kr, rear_force, rear_capacity)};
}

}  // namespace hlmpc
