// Seeded random lane-change MPC instances shared by the MPC and solver tests.
#pragma once

#include <random>

#include "hlmpc/hlmpc.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace hlmpc_test {

using Car = hlmpc::DynamicBicycle;

// An instance in the spirit of the lane-change scenario (spec §4): ego in the lower lane, chance
// ahead in the middle lane, a decision vector with weights Q_max in [0, weight_scale].
inline hlmpc::MpcInstance<Car> random_instance(std::mt19937_64& rng,
                                               const hlmpc::MpcSettings<Car>& settings,
                                               double weight_scale = 1.0) {
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  hlmpc::MpcInstance<Car> in;
  const double chance_x = 50 + 10 * normal(rng), chance_v = 4 * unit(rng);
  in.x0 << 30 + 2.5 * normal(rng), -2.5, 0, 3 + 5 * unit(rng), 0, 0;
  in.x_goal << chance_x, 2.5, 0, chance_v, 0, 0;
  Eigen::VectorXd z(13);
  z << chance_x + 5 * normal(rng), -2.5 + 2 * unit(rng), 0.2 * normal(rng), 3 + 5 * unit(rng), 0, 0,
      weight_scale * unit(rng), weight_scale * unit(rng), weight_scale * unit(rng),
      weight_scale * unit(rng), weight_scale * unit(rng), weight_scale * unit(rng), 3 * unit(rng);
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, settings);
  return in;
}

// Largest projected central-difference gradient of J with respect to the inputs, relative to the
// largest gradient entry: a solver-independent first-order optimality check.
template <class M>
double projected_gradient(const hlmpc::MpcProblem<M>& problem, const hlmpc::MpcInstance<M>& in,
                          const hlmpc::InputTrajectory<M>& u) {
  hlmpc::StateTrajectory<M> x(M::nx, problem.horizon() + 1);
  double worst = 0, largest = 0;
  const auto& s = problem.settings();
  for (int k = 0; k < problem.horizon(); ++k) {
    for (int j = 0; j < M::nu; ++j) {
      const double h = 1e-6;
      hlmpc::InputTrajectory<M> up = u, um = u;
      up(j, k) += h;
      um(j, k) -= h;
      problem.rollout(in.x0, up, x);
      const double jp = problem.cost(in, x, up);
      problem.rollout(in.x0, um, x);
      const double jm = problem.cost(in, x, um);
      const double g = (jp - jm) / (2 * h);
      largest = std::max(largest, std::abs(g));
      const double range = s.input_upper(j) - s.input_lower(j);
      double r = g;
      if (u(j, k) < s.input_lower(j) + 1e-4 * range) r = std::min(r, 0.0);
      if (u(j, k) > s.input_upper(j) - 1e-4 * range) r = std::max(r, 0.0);
      worst = std::max(worst, std::abs(r));
    }
  }
  return worst / std::max(1.0, largest);
}

}  // namespace hlmpc_test
