/// @file
/// Stage-wise cost and curvature terms of the Riccati-based solvers: the cost's derivatives, the
/// costate-weighted dynamics curvature (exact Hessian) and a trial point's stage cost.
#pragma once

#include <Eigen/Core>

#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/mpc/problem.hpp"

namespace hlmpc::detail {

// Cost gradient and diagonal Hessian (the cost's own, exact) of every stage. A stage has x, u,
// tracking_weight, and receives gx_cost, gu_cost, gv_cost (in u_{k-1}), hxx, hvv, huu.
template <class M, class Stages>
void stage_cost_derivatives(const MpcSettings<M>& set, const MpcInstance<M>& in, Stages& stages) {
  const int n = static_cast<int>(stages.size()) - 1;
  for (int k = 0; k <= n; ++k) {
    auto& s = stages[k];
    const State<M>& w = s.tracking_weight;
    s.gx_cost = 2.0 * set.state_weight.cwiseProduct(s.x - in.goal_at(k, set.dt)) +
                2.0 * w.cwiseProduct(s.x - in.tracking.reference);
    s.hxx = 2.0 * (set.state_weight + w);
    if (k < n) {
      const Input<M> before = k == 0 ? in.u_prev : stages[k - 1].u;
      const Input<M> rate = set.input_rate_weight.cwiseProduct(s.u - before);
      s.gu_cost = 2.0 * set.input_weight.cwiseProduct(s.u) + 2.0 * rate;
      s.gv_cost = -2.0 * rate;
      s.hvv = 2.0 * set.input_rate_weight;
      s.huu = 2.0 * (set.input_weight + set.input_rate_weight);
    } else {
      s.gu_cost.setZero();
      s.gv_cost.setZero();
      s.hvv.setZero();
      s.huu.setZero();
    }
  }
}

// Curvature of the dynamics weighted by each stage's costate (of x_{k+1}), by forward
// differences of the model's analytic Jacobians (any model qualifies); x_0 is fixed, so stage 0
// keeps only its input block. Non-finite curvature is dropped (Gauss-Newton at that stage).
template <class M, class Stages>
void stage_dynamics_curvature(const M& model, double dt, Stages& stages) {
  constexpr int nx = M::nx, nu = M::nu;
  const int n = static_cast<int>(stages.size()) - 1;
  for (int k = 0; k < n; ++k) {
    auto& s = stages[k];
    const Eigen::Matrix<double, nx + nu, nx + nu> h =
        weighted_dynamics_curvature(model, s.x, s.u, dt, s.costate, s.a, s.b);
    if (k == 0) {
      s.curv_xx.setZero();
      s.curv_ux.setZero();
    } else {
      s.curv_xx = h.template topLeftCorner<nx, nx>();
      s.curv_ux = h.template bottomLeftCorner<nu, nx>();
    }
    s.curv_uu = h.template bottomRightCorner<nu, nu>();
    if (!s.curv_xx.allFinite() || !s.curv_ux.allFinite() || !s.curv_uu.allFinite()) {
      s.curv_xx.setZero();
      s.curv_ux.setZero();
      s.curv_uu.setZero();
    }
  }
}

// Adds the cost of stage k of a trial point (x_trial, u_trial; no input term at the terminal
// stage) to `value`.
template <class M, class Stage>
void add_trial_stage_cost(double& value, const MpcSettings<M>& set, const MpcInstance<M>& in, int k,
                          const Stage& s, const Input<M>* before) {
  const State<M> dg = s.x_trial - in.goal_at(k, set.dt);
  const State<M> dt = s.x_trial - in.tracking.reference;
  value += dg.dot(set.state_weight.cwiseProduct(dg)) + dt.dot(s.tracking_weight.cwiseProduct(dt));
  if (before != nullptr) {
    const Input<M> du = s.u_trial - *before;
    value += s.u_trial.dot(set.input_weight.cwiseProduct(s.u_trial)) +
             du.dot(set.input_rate_weight.cwiseProduct(du));
  }
}

}  // namespace hlmpc::detail
