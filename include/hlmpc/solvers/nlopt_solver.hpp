/// @file
/// NLopt-backed MPC solver on the condensed (single-shooting) problem with adjoint gradients.
#pragma once

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <nlopt.hpp>
#include <string>
#include <utility>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"

namespace hlmpc {

/// Settings of the NLopt solver.
struct NloptSolverSettings {
  /// NLopt algorithm: `LD_SLSQP` (default), or any gradient-based one (`LD_MMA`, `LD_CCSAQ`,
  /// `LD_LBFGS`, ...). Algorithms without nonlinear constraints (`LD_LBFGS`, `LD_TNEWTON*`,
  /// `LD_VAR*`) get the road bounds as the exact L1 penalty in the objective.
  nlopt::algorithm algorithm = nlopt::LD_SLSQP;
  int max_iterations = 2000;  ///< cap on objective evaluations per NLopt run
  double tolerance = 1e-10;   ///< relative tolerance on the objective (ftol_rel)
  double deadline = std::numeric_limits<double>::infinity();  ///< wall-clock limit [s]
  int max_working_set_rounds = 6;  ///< re-solves that add violated road-bound stages as constraints
  double working_set_margin = 0.05;  ///< stages within this distance of a bound join the set [m]

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require_stopping_criteria(max_iterations, tolerance, deadline);
    detail::require(max_working_set_rounds >= 1, "max_working_set_rounds", max_working_set_rounds,
                    "must be at least 1");
    detail::require(working_set_margin >= 0, "working_set_margin", working_set_margin,
                    "must be non-negative");
  }
};

/// Parses an NLopt algorithm name such as "slsqp", "LD_SLSQP", "mma", "lbfgs" (case-insensitive);
/// throws hlmpc::invalid_argument naming the unknown algorithm.
inline nlopt::algorithm nlopt_algorithm_from_name(const std::string& given) {
  std::string name = given;
  for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (name.rfind("LD_", 0) != 0) name = "LD_" + name;
  static const std::pair<const char*, nlopt::algorithm> known[] = {
      {"LD_SLSQP", nlopt::LD_SLSQP},
      {"LD_MMA", nlopt::LD_MMA},
      {"LD_CCSAQ", nlopt::LD_CCSAQ},
      {"LD_LBFGS", nlopt::LD_LBFGS},
      {"LD_TNEWTON", nlopt::LD_TNEWTON},
      {"LD_TNEWTON_PRECOND_RESTART", nlopt::LD_TNEWTON_PRECOND_RESTART},
      {"LD_VAR1", nlopt::LD_VAR1},
      {"LD_VAR2", nlopt::LD_VAR2}};
  for (const auto& [n, a] : known) {
    if (name == n) return a;
  }
  throw invalid_argument(
      "solver = \"" + given +
      "\": unknown; expected structured, active-set, ipopt, or an NLopt algorithm: slsqp, "
      "mma, ccsaq, lbfgs, tnewton, tnewton_precond_restart, var1, var2");
}

/// MPC solver built on NLopt: the inputs are the variables (single shooting, the states are a
/// rollout), with box bounds; the objective's gradient comes from one adjoint (backward) sweep.
/// The soft road bounds enter as inequality constraints with one slack per stage, but only for the
/// stages in a working set: the problem is first solved without them, then re-solved with every
/// stage that came within `working_set_margin` of a bound added, until no stage outside the set
/// violates a bound. The objective is scaled by its value at the start point.
///
/// NLopt 2.7.1's quirks are handled: an exception thrown inside a callback is carried out and
/// reported (NLopt would flatten it into "nlopt failure"); `roundoff_limited` at a finite point is
/// treated as converged (the objective stopped changing); non-finite iterates make the callback
/// return a large value instead of NaN; and the `nlopt::opt` object lives inside `solve()`, so no
/// copy can call back into another solver object.
template <VehicleModel M>
class NloptSolver {
 public:
  using Model = M;                       ///< the vehicle model
  using Settings = NloptSolverSettings;  ///< solver settings

  /// Sets the inputs a `WarmStart::previous` solve starts from (for cross-checks between solvers).
  void set_start(const InputTrajectory<M>& u) {
    detail::require(u.cols() == problem_.horizon(), "u.cols()", u.cols(), "must equal the horizon");
    result_.u = u;
    has_solution_ = true;
  }

  /// A solver for `problem`.
  explicit NloptSolver(MpcProblem<M> problem, Settings settings = {})
      : problem_(std::move(problem)), settings_(settings) {
    settings_.validate();
    const int n = problem_.horizon();
    result_.x.resize(M::nx, n + 1);
    result_.u.resize(M::nu, n);
    x_.resize(M::nx, n + 1);
    a_.resize(n);
    b_.resize(n);
  }

  /// The problem.
  const MpcProblem<M>& problem() const { return problem_; }
  /// The settings.
  const Settings& settings() const { return settings_; }
  /// The result of the last solve.
  const SolveResult<M>& result() const { return result_; }
  /// Forgets the previous solution.
  void reset() { has_solution_ = false; }

  /// Solves one instance (see StructuredSolver::solve for the contract).
  const SolveResult<M>& solve(const MpcInstance<M>& instance, WarmStart start = WarmStart::cold) {
    problem_.validate(instance);
    const auto t0 = std::chrono::steady_clock::now();
    in_ = &instance;
    const int n = problem_.horizon();
    const auto& set = problem_.settings();
    std::vector<double> u(static_cast<std::size_t>(n * M::nu));
    for (int k = 0; k < n; ++k) {
      Input<M> uk = Input<M>::Zero();
      if (has_solution_ && start == WarmStart::shifted) {
        uk = result_.u.col(std::min(k + 1, n - 1));
      } else if (has_solution_ && start == WarmStart::previous) {
        uk = result_.u.col(k);
      }
      uk = uk.cwiseMax(set.input_lower).cwiseMin(set.input_upper);
      if (set.has_input_rate_bounds()) {
        const Input<M> before =
            k == 0 ? instance.u_prev
                   : Input<M>(Eigen::Map<const Input<M>>(u.data() + (k - 1) * M::nu));
        uk = set.project_input(uk, before);
      }
      for (int i = 0; i < M::nu; ++i) u[k * M::nu + i] = uk(i);
    }
    working_.assign(n + 1, false);
    result_.status = Status::failed;
    result_.message.clear();
    result_.iterations = 0;
    error_ = nullptr;
    const bool constrained_algorithm = supports_constraints(settings_.algorithm);
    penalty_in_objective_ = !constrained_algorithm;
    if (set.has_input_rate_bounds() && !constrained_algorithm) {
      throw invalid_argument(
          "NLopt algorithm " + std::string(nlopt::algorithm_name(settings_.algorithm)) +
          ": takes no constraints, so it cannot honour the input-rate bounds; use slsqp, mma or "
          "ccsaq");
    }
    rate_rows_.clear();
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < M::nu; ++i) {
        if (std::isfinite(set.input_rate_upper(i))) rate_rows_.push_back({k, i, 1.0});
        if (std::isfinite(set.input_rate_lower(i))) rate_rows_.push_back({k, i, -1.0});
      }
    }
    try {
      for (int round = 0; round < settings_.max_working_set_rounds; ++round) {
        run(u, t0);
        if (result_.status == Status::failed || !constrained_algorithm) break;
        // Stages outside the working set that violate, or come near, a bound join it.
        bool grown = false;
        for (int k = 1; k <= n; ++k) {
          const double py = x_(M::lateral_position_index, k);
          if (!working_[k] && (py > set.lateral_max - settings_.working_set_margin ||
                               py < set.lateral_min + settings_.working_set_margin)) {
            working_[k] = grown = true;
          }
        }
        if (!grown) break;
      }
    } catch (const invalid_argument&) {
      throw;
    } catch (const std::exception& e) {
      result_.status = Status::failed;
      result_.message = std::string("exception during the solve: ") + e.what();
    }
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < M::nu; ++i) result_.u(i, k) = u[k * M::nu + i];
    }
    try {
      problem_.rollout(in_->x0, result_.u, result_.x);
      result_.cost = problem_.cost(*in_, result_.x, result_.u);
      result_.constraint_violation = problem_.max_road_violation(result_.x);
      result_.kkt_residual = first_order_residual();
    } catch (const std::exception& e) {
      result_.status = Status::failed;
      if (result_.message.empty()) result_.message = std::string("exception: ") + e.what();
      result_.x.setConstant(NAN);
    }
    if (!result_.x.allFinite() && result_.status != Status::failed) {
      result_.status = Status::failed;
      result_.message = "the rollout of the solution is not finite";
    }
    has_solution_ = result_.status != Status::failed;
    result_.solve_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result_;
  }

 private:
  static bool supports_constraints(nlopt::algorithm a) {
    return a == nlopt::LD_SLSQP || a == nlopt::LD_MMA || a == nlopt::LD_CCSAQ;
  }

  // One NLopt run on the current working set; u holds the inputs on entry and exit.
  void run(std::vector<double>& u, std::chrono::steady_clock::time_point t0) {
    const int n = problem_.horizon();
    const auto& set = problem_.settings();
    std::vector<int> stages;
    for (int k = 1; k <= n; ++k) {
      if (working_[k]) stages.push_back(k);
    }
    slack_stage_ = stages;
    const int nv = n * M::nu + static_cast<int>(stages.size());
    std::vector<double> v(static_cast<std::size_t>(nv), 0.0), lower(v.size()), upper(v.size());
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < M::nu; ++i) {
        v[k * M::nu + i] = u[k * M::nu + i];
        lower[k * M::nu + i] = set.input_lower(i);
        upper[k * M::nu + i] = set.input_upper(i);
      }
    }
    evaluate_rollout(v.data());
    for (std::size_t j = 0; j < stages.size(); ++j) {
      const std::size_t idx = n * M::nu + j;
      v[idx] = problem_.road_violation(x_(M::lateral_position_index, stages[j])) + 1e-3;
      lower[idx] = 0.0;
      upper[idx] = HUGE_VAL;
    }
    scale_ = 1.0;
    scale_ = 1.0 / std::max(1.0, std::abs(objective(v.data(), nullptr)));

    nlopt::opt opt(settings_.algorithm, static_cast<unsigned>(nv));
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    opt.set_min_objective(&NloptSolver::objective_callback, this);
    if (!stages.empty()) {
      const std::vector<double> tol(2 * stages.size(), 1e-9);
      opt.add_inequality_mconstraint(&NloptSolver::constraint_callback, this, tol);
    }
    if (!rate_rows_.empty()) {
      const std::vector<double> tol(rate_rows_.size(), 1e-12);
      opt.add_inequality_mconstraint(&NloptSolver::rate_constraint_callback, this, tol);
    }
    opt.set_ftol_rel(settings_.tolerance);
    opt.set_maxeval(settings_.max_iterations);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (std::isfinite(settings_.deadline)) {
      opt.set_maxtime(std::max(1e-6, settings_.deadline - elapsed));
    }
    double value = 0;
    nlopt::result code = nlopt::FAILURE;
    try {
      code = opt.optimize(v, value);
    } catch (const nlopt::roundoff_limited&) {
      code = nlopt::FTOL_REACHED;  // the objective stopped changing at a finite point
    } catch (const nlopt::forced_stop&) {
      code = nlopt::FORCED_STOP;
    } catch (const std::exception& e) {
      if (!error_) {
        result_.status = Status::failed;
        result_.message = std::string("NLopt: ") + e.what();
        return;
      }
      code = nlopt::FORCED_STOP;
    }
    if (error_) {
      std::rethrow_exception(std::exchange(error_, nullptr));
    }
    result_.iterations += evaluations_;
    evaluations_ = 0;
    for (int i = 0; i < n * M::nu; ++i) u[i] = v[i];
    evaluate_rollout(v.data());
    switch (code) {
      case nlopt::SUCCESS:
      case nlopt::STOPVAL_REACHED:
      case nlopt::FTOL_REACHED:
      case nlopt::XTOL_REACHED:
        result_.status = Status::converged;
        break;
      case nlopt::MAXEVAL_REACHED:
        result_.status = Status::max_iterations;
        result_.message = "NLopt evaluation cap reached";
        break;
      case nlopt::MAXTIME_REACHED:
        result_.status = Status::deadline;
        result_.message = "deadline reached";
        break;
      default:
        result_.status = Status::failed;
        result_.message = "NLopt returned code " + std::to_string(static_cast<int>(code));
    }
  }

  void evaluate_rollout(const double* v) {
    const int n = problem_.horizon();
    x_.col(0) = in_->x0;
    for (int k = 0; k < n; ++k) {
      const Input<M> uk = Eigen::Map<const Input<M>>(v + k * M::nu);
      x_.col(k + 1) = problem_.model().step(State<M>(x_.col(k)), uk, problem_.settings().dt);
    }
  }

  // Scaled objective: smooth cost + rho * slacks (+ exact L1 penalty without constraints);
  // gradient by one adjoint sweep.
  double objective(const double* v, double* grad) {
    ++evaluations_;
    const int n = problem_.horizon();
    const auto& set = problem_.settings();
    evaluate_rollout(v);
    if (!x_.allFinite()) return 1e30;
    double j = 0;
    for (int k = 0; k <= n; ++k) {
      j += problem_.state_cost(*in_, k, x_.col(k));
      if (k < n) {
        const Input<M> uk = Eigen::Map<const Input<M>>(v + k * M::nu);
        const Input<M> before =
            k == 0 ? in_->u_prev : Input<M>(Eigen::Map<const Input<M>>(v + (k - 1) * M::nu));
        j += problem_.input_cost(uk, before);
      }
      if (penalty_in_objective_ && k >= 1) {
        j += set.road_penalty * problem_.road_violation(x_(M::lateral_position_index, k));
      }
    }
    for (std::size_t s = 0; s < slack_stage_.size(); ++s) j += set.road_penalty * v[n * M::nu + s];
    if (grad) {
      State<M> lam = state_gradient(n, x_.col(n));
      for (int k = n - 1; k >= 0; --k) {
        const State<M> xk = x_.col(k);
        const Input<M> uk = Eigen::Map<const Input<M>>(v + k * M::nu);
        const Input<M> before =
            k == 0 ? in_->u_prev : Input<M>(Eigen::Map<const Input<M>>(v + (k - 1) * M::nu));
        problem_.model().jacobians(xk, uk, set.dt, a_[k], b_[k]);
        Input<M> g = 2.0 * set.input_weight.cwiseProduct(uk) +
                     2.0 * set.input_rate_weight.cwiseProduct(uk - before) +
                     b_[k].transpose() * lam;
        if (k + 1 < n) {
          const Input<M> after = Eigen::Map<const Input<M>>(v + (k + 1) * M::nu);
          g -= 2.0 * set.input_rate_weight.cwiseProduct(after - uk);
        }
        for (int i = 0; i < M::nu; ++i) grad[k * M::nu + i] = scale_ * g(i);
        lam = state_gradient(k, xk) + a_[k].transpose() * lam;
      }
      for (std::size_t s = 0; s < slack_stage_.size(); ++s) {
        grad[n * M::nu + s] = scale_ * set.road_penalty;
      }
    }
    return scale_ * j;
  }

  State<M> state_gradient(int k, const State<M>& x) const {
    const auto& set = problem_.settings();
    State<M> g = 2.0 * set.state_weight.cwiseProduct(x - in_->goal_at(k, set.dt)) +
                 2.0 * problem_.tracking_weight(*in_, k).cwiseProduct(x - in_->tracking.reference);
    if (penalty_in_objective_ && k >= 1) {
      const double py = x(M::lateral_position_index);
      if (py > set.lateral_max) g(M::lateral_position_index) += set.road_penalty;
      if (py < set.lateral_min) g(M::lateral_position_index) -= set.road_penalty;
    }
    return g;
  }

  // Constraints for the working-set stages j: p_y - max - s_j <= 0 and min - p_y - s_j <= 0,
  // with the Jacobian from forward sensitivities d x_k / d u_i.
  void constraints(unsigned m, double* result, const double* v, double* grad) {
    const int n = problem_.horizon();
    const auto& set = problem_.settings();
    const int nv = n * M::nu + static_cast<int>(slack_stage_.size());
    evaluate_rollout(v);
    for (std::size_t j = 0; j < slack_stage_.size(); ++j) {
      const double py = x_(M::lateral_position_index, slack_stage_[j]);
      const double s = v[n * M::nu + j];
      result[2 * j] = py - set.lateral_max - s;
      result[2 * j + 1] = set.lateral_min - py - s;
    }
    if (!grad) return;
    std::fill(grad, grad + static_cast<std::size_t>(m) * nv, 0.0);
    for (int k = 0; k < n; ++k) {
      problem_.model().jacobians(State<M>(x_.col(k)),
                                 Input<M>(Eigen::Map<const Input<M>>(v + k * M::nu)), set.dt, a_[k],
                                 b_[k]);
    }
    const int last = slack_stage_.empty() ? 0 : slack_stage_.back();
    for (int i = 0; i < last; ++i) {
      // Sensitivity of x_k to u_i, for k = i + 1 .. last.
      InputJacobian<M> s = b_[i];
      std::size_t j = 0;
      while (j < slack_stage_.size() && slack_stage_[j] < i + 1) ++j;
      for (int k = i + 1; k <= last; ++k) {
        if (j < slack_stage_.size() && slack_stage_[j] == k) {
          for (int c = 0; c < M::nu; ++c) {
            grad[(2 * j) * nv + i * M::nu + c] = s(M::lateral_position_index, c);
            grad[(2 * j + 1) * nv + i * M::nu + c] = -s(M::lateral_position_index, c);
          }
          ++j;
        }
        if (k < last) s = a_[k] * s;
      }
    }
    for (std::size_t j = 0; j < slack_stage_.size(); ++j) {
      grad[(2 * j) * nv + n * M::nu + j] = -1.0;
      grad[(2 * j + 1) * nv + n * M::nu + j] = -1.0;
    }
  }

  // The input-rate constraints, sign (u_k,i - u_{k-1},i - dt bound) <= 0 for each bounded side
  // (linear in the inputs).
  void rate_constraints(unsigned m, double* result, const double* v, double* grad) const {
    const auto& set = problem_.settings();
    const int nv = problem_.horizon() * M::nu + static_cast<int>(slack_stage_.size());
    if (grad) std::fill(grad, grad + static_cast<std::size_t>(m) * nv, 0.0);
    for (std::size_t r = 0; r < rate_rows_.size(); ++r) {
      const auto [k, i, sign] = rate_rows_[r];
      const double before = k == 0 ? in_->u_prev(i) : v[(k - 1) * M::nu + i];
      const double bound = sign > 0 ? set.input_rate_upper(i) : set.input_rate_lower(i);
      result[r] = sign * (v[k * M::nu + i] - before - set.dt * bound);
      if (grad) {
        grad[r * nv + k * M::nu + i] = sign;
        if (k > 0) grad[r * nv + (k - 1) * M::nu + i] = -sign;
      }
    }
  }

  static void rate_constraint_callback(unsigned m, double* result, unsigned, const double* v,
                                       double* grad, void* data) {
    static_cast<const NloptSolver*>(data)->rate_constraints(m, result, v, grad);
  }

  static double objective_callback(unsigned, const double* v, double* grad, void* data) {
    auto* self = static_cast<NloptSolver*>(data);
    try {
      return self->objective(v, grad);
    } catch (...) {
      self->error_ = std::current_exception();
      throw nlopt::forced_stop();
    }
  }

  static void constraint_callback(unsigned m, double* result, unsigned, const double* v,
                                  double* grad, void* data) {
    auto* self = static_cast<NloptSolver*>(data);
    try {
      self->constraints(m, result, v, grad);
    } catch (...) {
      self->error_ = std::current_exception();
      throw nlopt::forced_stop();
    }
  }

  // Projected reduced gradient of the penalised cost, relative to its scale (stages at a road
  // bound exactly are not resolved by this measure; see docs/mpc.md).
  double first_order_residual() {
    const int n = problem_.horizon();
    const auto& set = problem_.settings();
    if (!result_.x.allFinite()) return NAN;
    const bool keep = penalty_in_objective_;
    penalty_in_objective_ = true;
    x_ = result_.x;
    State<M> lam = state_gradient(n, x_.col(n));
    double worst = 0, scale = 0;
    for (int k = n - 1; k >= 0; --k) {
      const State<M> xk = x_.col(k);
      const Input<M> uk = result_.u.col(k);
      const Input<M> before = k == 0 ? in_->u_prev : Input<M>(result_.u.col(k - 1));
      problem_.model().jacobians(xk, uk, set.dt, a_[k], b_[k]);
      Input<M> g = 2.0 * set.input_weight.cwiseProduct(uk) +
                   2.0 * set.input_rate_weight.cwiseProduct(uk - before) + b_[k].transpose() * lam;
      if (k + 1 < n)
        g -= 2.0 * set.input_rate_weight.cwiseProduct(Input<M>(result_.u.col(k + 1)) - uk);
      scale = std::max(scale, g.cwiseAbs().maxCoeff());
      for (int i = 0; i < M::nu; ++i) {
        const double range = set.input_upper(i) - set.input_lower(i);
        const double at_lower = uk(i) <= set.input_lower(i) + 1e-9 * range;
        const double at_upper = uk(i) >= set.input_upper(i) - 1e-9 * range;
        double r = g(i);
        if (at_lower) r = std::min(r, 0.0);
        if (at_upper) r = std::max(r, 0.0);
        worst = std::max(worst, std::abs(r));
      }
      lam = state_gradient(k, xk) + a_[k].transpose() * lam;
    }
    penalty_in_objective_ = keep;
    return worst / std::max(1.0, scale);
  }

  MpcProblem<M> problem_;
  Settings settings_;
  SolveResult<M> result_;
  StateTrajectory<M> x_;
  std::vector<StateJacobian<M>> a_;
  std::vector<InputJacobian<M>> b_;
  std::vector<bool> working_;
  std::vector<int> slack_stage_;
  struct RateRow {
    int stage, input;
    double sign;  // +1: the upper bound, -1: the lower one
  };
  std::vector<RateRow> rate_rows_;
  const MpcInstance<M>* in_ = nullptr;
  std::exception_ptr error_;
  double scale_ = 1.0;
  int evaluations_ = 0;
  bool penalty_in_objective_ = false;
  bool has_solution_ = false;
};

}  // namespace hlmpc
