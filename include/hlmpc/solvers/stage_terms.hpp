/// @file
/// Stage-wise pieces shared by the Riccati-based solvers: cost derivatives, the costate-weighted
/// dynamics curvature, trial costs, the guarded solve and the result assembly.
#pragma once

#include <chrono>
#include <cmath>
#include <exception>
#include <string>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"

namespace hlmpc::detail {

// Cost gradient and diagonal Hessian (the cost's own, exact) of every stage. A stage has x, u,
// tracking_weight, and receives gx_cost, gu_cost, gv_cost (in u_{k-1}), hxx, hvv, huu.
template <class M, class Stages>
void stage_cost_derivatives(const MpcSettings<M>& set, const MpcInstance<M>& in, Stages& stages) {
  const int n = static_cast<int>(stages.size()) - 1;
  for (int k = 0; k <= n; ++k) {
    auto& s = stages[k];
    const State<M>& w = s.tracking_weight;
    s.gx_cost = 2.0 * set.state_weight.cwiseProduct(s.x - in.x_goal) +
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
void add_trial_stage_cost(double& value, const MpcSettings<M>& set, const MpcInstance<M>& in,
                          const Stage& s, const Input<M>* before) {
  const State<M> dg = s.x_trial - in.x_goal;
  const State<M> dt = s.x_trial - in.tracking.reference;
  value += dg.dot(set.state_weight.cwiseProduct(dg)) + dt.dot(s.tracking_weight.cwiseProduct(dt));
  if (before != nullptr) {
    const Input<M> du = s.u_trial - *before;
    value += s.u_trial.dot(set.input_weight.cwiseProduct(s.u_trial)) +
             du.dot(set.input_rate_weight.cwiseProduct(du));
  }
}

// Runs a solve: `run` throws hlmpc::invalid_argument for bad input (passed on); any other
// exception becomes a failed status with its message, as does one from `finish`, after which the
// result's states are NaN and `has_solution` is cleared.
template <class M, class Run, class Finish>
void guarded_solve(SolveResult<M>& result, std::chrono::steady_clock::time_point t0,
                   bool& has_solution, Run&& run, Finish&& finish) {
  const auto failed = [&](const std::exception& e) {
    result.status = Status::failed;
    result.message = std::string("exception during the solve: ") + e.what();
  };
  try {
    run();
  } catch (const invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    failed(e);
  }
  try {
    finish();
  } catch (const std::exception& e) {
    failed(e);
    result.x.setConstant(NAN);
    has_solution = false;
    result.solve_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

// Fills `result` from the stages' inputs: their rollout from x_0 (NaN if the inputs are not
// finite), cost, road violation, residual (NaN for a failed solve) and solve time. Returns whether
// it holds a solution that may warm-start the next solve.
template <class M, class Stages>
bool finish_result(const MpcProblem<M>& problem, const MpcInstance<M>& in, const Stages& stages,
                   double kkt, std::chrono::steady_clock::time_point t0, SolveResult<M>& result) {
  const int n = problem.horizon();
  for (int k = 0; k < n; ++k) result.u.col(k) = stages[k].u;
  if (result.u.allFinite()) {
    problem.rollout(in.x0, result.u, result.x);
  } else {
    result.x.setConstant(NAN);
  }
  result.cost = problem.cost(in, result.x, result.u);
  result.constraint_violation = problem.max_road_violation(result.x);
  result.kkt_residual = result.status == Status::failed ? NAN : kkt;
  if (result.status != Status::failed && !result.x.allFinite()) {
    result.status = Status::failed;
    result.message = "the rollout of the solution is not finite";
  }
  result.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result.status != Status::failed;
}

}  // namespace hlmpc::detail
