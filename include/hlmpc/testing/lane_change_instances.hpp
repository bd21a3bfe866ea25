/// @file
/// The random lane-change MPC instances the benchmarks time and the optimality checks compare
/// solvers on: one distribution, so that a benchmark's numbers and a test's verdict refer to the
/// same problems.
#pragma once

#include <Eigen/Core>
#include <random>

#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/mpc/problem.hpp"

namespace hlmpc::testing {

/// A lane change into a gap: the ego car in the right lane (p_y = -2.5 m) behind it, the gap
/// about 20 m ahead in the left lane, moving at 0-4 m/s, and a random augmented-layout decision
/// (references near the gap, weights in [0, 1], tracking time 1-3 s). Seeds give independent
/// instances.
inline MpcInstance<DynamicBicycle> lane_change_instance(
    unsigned seed, const MpcSettings<DynamicBicycle>& settings = {}) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  MpcInstance<DynamicBicycle> in;
  const double chance_x = 50 + 10 * normal(rng), chance_v = 4 * unit(rng);
  in.x0 << 30 + 2.5 * normal(rng), -2.5, 0, 3 + 5 * unit(rng), 0, 0;
  in.x_goal << chance_x, 2.5, 0, chance_v, 0, 0;
  Eigen::VectorXd z(13);
  z << chance_x - 5 + 2 * normal(rng), -2.5 + 2 * unit(rng), 0.1 * normal(rng), 3 + 5 * unit(rng),
      0, 0, unit(rng), unit(rng), unit(rng), unit(rng), unit(rng), unit(rng), 1 + 2 * unit(rng);
  in.tracking = AugmentedLayout::tracking<DynamicBicycle>(z, settings);
  return in;
}

}  // namespace hlmpc::testing
