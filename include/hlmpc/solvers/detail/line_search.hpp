/// @file
/// The globalisation both Riccati-based solvers share: the nonlinear forward pass that turns a
/// Riccati step into a trial point, and the backtracking search on a merit function along it.
#pragma once

#include <algorithm>
#include <cmath>

#include "hlmpc/core/concepts.hpp"

namespace hlmpc::detail {

/// Nonlinear forward pass (as in DDP): the inputs follow the step, u_k + alpha k_k + K_k dz_k,
/// with the feedback on the deviation dz_k of the simulated states (and of the previous input)
/// from the iterate, then `project(k, u)` into their bounds; every trial point is a rollout. A
/// stage has x, u, feedforward, gain and receives x_trial, u_trial.
template <VehicleModel M, class Stages, class Project>
void feedback_rollout(const M& model, double dt, const State<M>& x0, double alpha, Stages& stages,
                      const Project& project) {
  constexpr int nx = M::nx, nu = M::nu;
  const int n = static_cast<int>(stages.size()) - 1;
  Eigen::Matrix<double, nx + nu, 1> dz = Eigen::Matrix<double, nx + nu, 1>::Zero();
  stages[0].x_trial = x0;
  for (int k = 0; k < n; ++k) {
    auto& s = stages[k];
    if (k > 0) {
      dz.template head<nx>() = s.x_trial - s.x;
      dz.template tail<nu>() = stages[k - 1].u_trial - stages[k - 1].u;
    }
    const Input<M> u = s.u + alpha * s.feedforward + s.gain * dz;
    s.u_trial = project(k, u);
    stages[k + 1].x_trial = model.step(s.x_trial, s.u_trial, dt);
  }
}

/// Backtracking by halving from alpha = 1: the first alpha whose `merit(alpha)` satisfies
/// Armijo's condition with `slope`, the directional derivative at alpha = 0 (with an allowance
/// of 1e-12 |phi0| for round-off, once the predicted decrease is below it); 0 when none of the
/// `max_halvings` + 1 trials does.
template <class Merit>
double backtracking(double phi0, double slope, int max_halvings, const Merit& merit) {
  const double roundoff = 1e-12 * std::abs(phi0);
  double alpha = 1.0;
  for (int i = 0; i <= max_halvings; ++i, alpha *= 0.5) {
    if (merit(alpha) <= phi0 + 1e-4 * alpha * std::min(slope, 0.0) + roundoff) return alpha;
  }
  return 0.0;
}

}  // namespace hlmpc::detail
