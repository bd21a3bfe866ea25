/// @file
/// Structured interior-point SQP for the MPC: Gauss-Newton Hessian, Riccati recursion, O(N).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"
#include "hlmpc/solvers/detail/interior_point_line_search.hpp"
#include "hlmpc/solvers/detail/interior_point_step.hpp"
#include "hlmpc/solvers/detail/riccati.hpp"
#include "hlmpc/solvers/detail/solve_frame.hpp"
#include "hlmpc/solvers/detail/stage_terms.hpp"
#include "hlmpc/solvers/structured_solver_settings.hpp"

namespace hlmpc {

/// The default, real-time MPC solver: a primal-dual interior-point method applied directly to the
/// multiple-shooting NLP, with a Gauss-Newton Hessian (the cost is quadratic; only the dynamics'
/// curvature is dropped), Mehrotra predictor-corrector steps, and an L1 merit line search.
///
/// Each iteration linearises the dynamics once and solves the Newton system by one Riccati
/// factorisation of the stage-wise problem (augmented state `[x_k; u_{k-1}]`, so the input-rate
/// term is a stage cost), with two back-substitutions: O(N) work on fixed-size blocks. The input
/// bounds are hard constraints kept strictly feasible; the road bounds on the lateral position are
/// soft, through non-negative slacks with an exact L1 penalty, so any initial state is solvable.
/// All storage is sized in the constructor: `solve()` does not allocate on the success path.
///
/// @code
/// hlmpc::MpcProblem<hlmpc::DynamicBicycle> problem;
/// hlmpc::StructuredSolver<hlmpc::DynamicBicycle> solver(problem);
/// hlmpc::MpcInstance<hlmpc::DynamicBicycle> instance;  // x0, u_prev, t, x_goal, tracking
/// const auto& r = solver.solve(instance);              // cold start
/// const auto& next = solver.solve(instance_one_step_later, hlmpc::WarmStart::shifted);
/// @endcode
template <VehicleModel M>
class StructuredSolver {
 public:
  using Model = M;                            ///< the vehicle model
  using Settings = StructuredSolverSettings;  ///< solver settings

  /// A solver for `problem`, with storage for its horizon.
  explicit StructuredSolver(MpcProblem<M> problem, Settings settings = {});
  /// Copies, with the other solver's storage and last solution (its warm start).
  StructuredSolver(const StructuredSolver& other);
  /// Moves.
  StructuredSolver(StructuredSolver&& other) noexcept;
  /// Copy-assigns.
  StructuredSolver& operator=(const StructuredSolver& other);
  /// Move-assigns.
  StructuredSolver& operator=(StructuredSolver&& other) noexcept;
  ~StructuredSolver();  ///< Releases the storage.

  /// The problem.
  const MpcProblem<M>& problem() const { return problem_; }
  /// The settings.
  const Settings& settings() const { return settings_; }
  /// Replaces the settings (validated).
  void set_settings(const Settings& s);
  /// The result of the last solve.
  const SolveResult<M>& result() const { return record_.result; }
  /// Forgets the previous solution: the next warm start falls back to a cold one.
  void reset() { record_.has_solution = false; }

  /// Solves one instance from a cold start at the given inputs (projected into their bounds),
  /// for example another controller's plan; throws hlmpc::invalid_argument on a non-finite entry
  /// or a trajectory of the wrong size.
  const SolveResult<M>& solve(const MpcInstance<M>& instance,
                              const InputTrajectory<M>& initial_inputs);

  /// Solves one instance; throws hlmpc::invalid_argument on a non-finite or negative entry.
  /// Non-convergence and numerical failure are statuses of the returned result.
  const SolveResult<M>& solve(const MpcInstance<M>& instance, WarmStart start = WarmStart::cold);

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr int nx = M::nx;
  static constexpr int nu = M::nu;
  static constexpr int iy = M::lateral_position_index;
  using Stage = detail::InteriorPointStage<M>;
  using Xv = typename Stage::Xv;
  using Uv = typename Stage::Uv;
  using Soft = typename Stage::Soft;

  const MpcSettings<M>& ms() const { return problem_.settings(); }
  const MpcInstance<M>& in() const { return *record_.instance; }
  int horizon() const { return problem_.horizon(); }
  // The step algebra on this solver's stages.
  detail::InteriorPointStep<M> step() { return {ms(), in().u_prev, stages_}; }
  bool rates() const { return ms().has_input_rate_bounds(); }

  // ---------------------------------------------------------------- start point
  void initialise(WarmStart start) {
    const int n = horizon();
    for (int k = 0; k <= n; ++k) stages_[k].tracking_weight = problem_.tracking_weight(in(), k);
    const bool warm = record_.has_solution && start != WarmStart::cold;
    if (warm && start == WarmStart::shifted) {
      for (int k = 0; k < n; ++k) {
        Stage& s = stages_[k];
        const Stage& t = stages_[k + 1];
        s.x = t.x;
        s.s_hi = t.s_hi;
        s.s_lo = t.s_lo;
        s.eta = t.eta;
        if (k + 1 < n) {
          s.u = t.u;
          s.lam_lo = t.lam_lo;
          s.lam_hi = t.lam_hi;
          s.mu_lo = t.mu_lo;
          s.mu_hi = t.mu_hi;
        }
      }
    }
    // Inputs strictly inside their bounds, then states rolled out from the measured x0: the
    // start is dynamically consistent whatever the start mode (a shifted plan is not, otherwise).
    const Uv margin = 1e-4 * (ms().input_upper - ms().input_lower);
    for (int k = 0; k < n; ++k) {
      Uv& u = stages_[k].u;
      if (!warm) {
        if (record_.initial_inputs != nullptr) {
          u = record_.initial_inputs->col(k);
        } else {
          u.setZero();
        }
      }
      u = u.cwiseMax(ms().input_lower + margin).cwiseMin(ms().input_upper - margin);
      if (rates()) {
        const Uv before = k == 0 ? in().u_prev : Uv(stages_[k - 1].u);
        // A cold start moves from u_prev towards its inputs at half the rate bounds, so that it
        // starts central in the rate bounds too (not on them, after a u_prev far from zero).
        if (!warm) u = detail::InteriorPointStep<M>::half_rate_towards(ms(), u, before);
        u = detail::InteriorPointStep<M>::strictly_reachable(ms(), u, before, margin);
      }
    }
    stages_[0].x = in().x0;
    for (int k = 0; k < n; ++k) {
      stages_[k + 1].x = problem_.model().step(Xv(stages_[k].x), Uv(stages_[k].u), ms().dt);
    }
    // Strict interiority of the inputs and slacks, and duals that match the barrier parameter. A
    // cold start scales the barrier with the cost gradient, so that the initial duals can balance
    // it (the weights differ by orders of magnitude between instances).
    const double mu0 = (warm ? settings_.warm_barrier : settings_.initial_barrier) *
                       std::max(1.0, cold_gradient_scale());
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      if (k < n) {
        s.d_lo = s.u - ms().input_lower;
        s.d_hi = ms().input_upper - s.u;
        if (warm) {
          s.lam_lo = s.lam_lo.cwiseMax(mu0 * s.d_lo.cwiseInverse());
          s.lam_hi = s.lam_hi.cwiseMax(mu0 * s.d_hi.cwiseInverse());
        } else {
          s.lam_lo = mu0 * s.d_lo.cwiseInverse();
          s.lam_hi = mu0 * s.d_hi.cwiseInverse();
        }
        if (rates()) {
          detail::InteriorPointStep<M>::rate_distances(
              ms(), s.u, k == 0 ? in().u_prev : Uv(stages_[k - 1].u), s.r_lo, s.r_hi);
          // An unbounded side (infinite distance) keeps a zero dual.
          const Uv lo = mu0 * s.r_lo.cwiseInverse(), hi = mu0 * s.r_hi.cwiseInverse();
          s.mu_lo = warm ? s.mu_lo.cwiseMax(lo) : lo;
          s.mu_hi = warm ? s.mu_hi.cwiseMax(hi) : hi;
        }
      }
      if (k >= 1) {
        const double py = s.x(iy);
        const double slack_floor = 1e-3;
        if (warm) {
          s.s_hi = std::max({s.s_hi, py - ms().lateral_max + slack_floor, slack_floor});
          s.s_lo = std::max({s.s_lo, ms().lateral_min - py + slack_floor, slack_floor});
        } else {
          s.s_hi = std::max(0.0, py - ms().lateral_max) + 0.1;
          s.s_lo = std::max(0.0, ms().lateral_min - py) + 0.1;
        }
        detail::soft_distances(ms(), s.x(iy), s.s_hi, s.s_lo, s.e);
        for (int i = 0; i < 4; ++i) {
          s.eta(i) = warm ? std::max(s.eta(i), mu0 / s.e(i)) : mu0 / s.e(i);
        }
        // An exact penalty needs eta_1 + eta_2 <= rho; keep the start consistent with it.
        s.eta = s.eta.cwiseMin(0.5 * ms().road_penalty);
      }
    }
  }

  // Largest reduced cost gradient |dJ/du| at the start point, times the mean input range.
  double cold_gradient_scale() {
    const int n = horizon();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      problem_.model().jacobians(s.x, s.u, ms().dt, s.a, s.b);
    }
    cost_derivatives();
    Xv lam_x = stages_[n].gx_cost;
    Uv lam_v = Uv::Zero();
    double g = 0;
    for (int k = n - 1; k >= 0; --k) {
      const Stage& s = stages_[k];
      const Uv gu = s.gu_cost + s.b.transpose() * lam_x + lam_v;
      g = std::max(g, gu.cwiseAbs().maxCoeff());
      lam_x = s.gx_cost + s.a.transpose() * lam_x;
      lam_v = s.gv_cost;
    }
    const double range = (ms().input_upper - ms().input_lower).mean();
    return std::isfinite(g) ? 1e-3 * g * range : 1.0;
  }

  // ---------------------------------------------------------------- main loop
  void iterate(Clock::time_point t0) {
    const int cap = settings_.real_time_iteration ? 1 : settings_.max_iterations;
    regularisation_ = 0.0;
    exact_used_ = false;
    record_.result.iterations = 0;
    record_.result.status = Status::max_iterations;
    for (int it = 0;; ++it) {
      if (!linearise()) return;
      record_.kkt = kkt_residual();
      if (record_.kkt <= settings_.tolerance) {
        record_.result.status = Status::converged;
        return;
      }
      if (it >= cap) {
        record_.result.status = Status::max_iterations;
        record_.result.message = "iteration cap reached";
        return;
      }
      if (std::chrono::duration<double>(Clock::now() - t0).count() >= settings_.deadline) {
        record_.result.status = Status::deadline;
        record_.result.message = "deadline reached";
        return;
      }
      if (!newton_step()) return;
      record_.result.iterations = it + 1;
    }
  }

  // Evaluates the dynamics, their Jacobians and the defects at the current iterate.
  bool linearise() {
    const int n = horizon();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      const Xv next = problem_.model().step(s.x, s.u, ms().dt);
      problem_.model().jacobians(s.x, s.u, ms().dt, s.a, s.b);
      if (!next.allFinite() || !s.a.allFinite() || !s.b.allFinite()) {
        fail("the model returned a non-finite value at stage " + std::to_string(k));
        return false;
      }
      s.c = next - stages_[k + 1].x;
    }
    return true;
  }

  // Cost gradient and Hessian (Gauss-Newton: the cost's own, exact) at every stage.
  void cost_derivatives() { detail::stage_cost_derivatives(ms(), in(), stages_); }

  // First-order residual at the current iterate with the current duals (IPOPT's scaling).
  double kkt_residual() {
    cost_derivatives();
    const int n = horizon();
    double stationarity = 0, defect = 0, complementarity = 0, multipliers = 0;
    int count = 0;
    // Adjoint recursion: lambda_k = grad_{z_k} L + F' lambda_{k+1}; the x-stationarity holds by
    // construction, so the residual is the input and slack stationarity.
    Xv lam_x = stages_[n].gx_cost;
    lam_x(iy) += stages_[n].eta(0) - stages_[n].eta(2);
    Uv lam_v = Uv::Zero();
    const bool with_rates = rates();
    for (int k = n - 1; k >= 0; --k) {
      Stage& s = stages_[k];
      s.costate = lam_x;
      Uv gu = s.gu_cost - s.lam_lo + s.lam_hi + s.b.transpose() * lam_x + lam_v;
      if (with_rates) {
        // The rate bounds of stage k on u_k; those of stage k + 1 arrive through lam_v.
        gu += s.mu_hi - s.mu_lo;
        for (int i = 0; i < nu; ++i) {
          if (std::isfinite(ms().input_rate_lower(i))) {
            complementarity = std::max(complementarity, s.mu_lo(i) * s.r_lo(i));
            multipliers += s.mu_lo(i);
            ++count;
          }
          if (std::isfinite(ms().input_rate_upper(i))) {
            complementarity = std::max(complementarity, s.mu_hi(i) * s.r_hi(i));
            multipliers += s.mu_hi(i);
            ++count;
          }
        }
      }
      stationarity = std::max(stationarity, gu.cwiseAbs().maxCoeff());
      defect = std::max(defect, s.c.cwiseAbs().maxCoeff());
      complementarity = std::max({complementarity, s.lam_lo.cwiseProduct(s.d_lo).maxCoeff(),
                                  s.lam_hi.cwiseProduct(s.d_hi).maxCoeff()});
      multipliers += s.lam_lo.sum() + s.lam_hi.sum() + lam_x.cwiseAbs().sum();
      count += 2 * nu + nx;
      const Stage& next = stages_[k + 1];
      stationarity =
          std::max({stationarity, std::abs(ms().road_penalty - next.eta(0) - next.eta(1)),
                    std::abs(ms().road_penalty - next.eta(2) - next.eta(3))});
      complementarity = std::max(complementarity, next.eta.cwiseProduct(next.e).maxCoeff());
      multipliers += next.eta.sum();
      count += 4;
      if (k > 0) {
        Xv gx = s.gx_cost;
        gx(iy) += s.eta(0) - s.eta(2);
        lam_x = gx + s.a.transpose() * lam_x;
        lam_v = s.gv_cost;
        if (with_rates) lam_v += s.mu_lo - s.mu_hi;
      }
    }
    const double scale = std::max(100.0, multipliers / std::max(count, 1)) / 100.0;
    kkt_scale_ = scale;
    stationarity_ = std::max(stationarity / scale, defect);
    return std::max({stationarity / scale, complementarity / scale, defect});
  }

  // Curvature of the dynamics weighted by the costates (symmetrised).
  void dynamics_curvature() {
    detail::stage_dynamics_curvature(problem_.model(), ms().dt, stages_);
  }

  // Riccati factorisation (with_factor) and back-substitution for the current gradients;
  // `regularisation` is added to the input and state Hessians. Returns false when an input
  // Hessian is not positive definite.
  bool riccati(bool with_factor, double regularisation = 0.0) {
    return detail::riccati<true>(stages_, with_factor, exact_, regularisation,
                                 detail::NoFixedInputs{});
  }

  // One Mehrotra predictor-corrector Newton step with a merit line search.
  bool newton_step() {
    const double mu = step().mean_complementarity(0, 0);
    // Far from a solution the costates are poor and the exact Hessian strongly indefinite:
    // Gauss-Newton until the residual falls below exact_hessian_below (and, once below, until it
    // rises above exact_hessian_hysteresis times that).
    const double below =
        settings_.exact_hessian_below * (exact_used_ ? settings_.exact_hessian_hysteresis : 1.0);
    const bool want_exact = settings_.hessian == Settings::Hessian::exact && record_.kkt < below;
    exact_used_ = exact_used_ || want_exact;
    if (want_exact) dynamics_curvature();
    // Levenberg-Marquardt safeguard of the exact Hessian: a step without progress is recomputed
    // with a larger regularisation; after a few, with the Gauss-Newton Hessian.
    // The Mehrotra corrector's direction need not descend on the barrier objective; a step that
    // makes no progress is recomputed as a plain barrier Newton step (a descent direction with a
    // positive definite Hessian), then with more regularisation, then with Gauss-Newton.
    constexpr int exact_attempts = 4;
    for (int attempt = 0;; ++attempt) {
      exact_ = want_exact && attempt <= exact_attempts;
      // A real-time iteration takes the plain barrier step directly: one attempt, no retries.
      const bool corrector =
          attempt == 0 && !settings_.real_time_iteration && settings_.second_order_correction;
      double alpha_dual = 0;
      const double alpha = try_step(mu, alpha_dual, corrector);
      if (alpha < 0) return false;
      if (alpha > 0 || attempt > exact_attempts) {
        step().apply(alpha_dual);
        if (exact_ && alpha == 1.0) regularisation_ *= 0.1;
        if (regularisation_ < 1e-9 * hessian_scale()) regularisation_ = 0.0;
        return true;
      }
      // (Without the corrector, attempt 0 was already the plain step.)
      if (attempt >= 1 || !settings_.second_order_correction) {
        regularisation_ = std::max(1e-6 * hessian_scale(), 10.0 * regularisation_);
      }
    }
  }

  // Predictor-corrector step and line search; returns the primal step length (negative on
  // failure) and sets the dual step length.
  double try_step(double mu, double& alpha_dual, bool corrector) {
    const int n = horizon();
    // Predictor (affine scaling): targets zero.
    const auto zero_u = [](int, int) { return Uv::Zero().eval(); };
    const auto zero_s = [](int) { return Soft::Zero().eval(); };
    cost_derivatives();
    step().assemble(zero_u, zero_s, true);
    // Regularise until the input Hessians are positive definite: the exact Hessian may be
    // indefinite, and round-off in the Riccati recursion can make even Gauss-Newton's lose it
    // when barrier terms are huge.
    double reg = exact_ ? regularisation_ : 0.0;
    while (!riccati(true, reg)) {
      reg = std::max(1e-6 * hessian_scale(), 10.0 * reg);
      if (reg > 1e12 * hessian_scale()) {
        if (!exact_) {
          fail("the input Hessian is not positive definite, even regularised");
          return -1.0;
        }
        exact_ = false;
        reg = 0.0;
      }
    }
    if (exact_) regularisation_ = reg;
    step().forward(zero_u, zero_s);
    if (!step().step_is_finite()) {
      fail("the predictor step is not finite (ill-conditioned or non-finite problem data)");
      return -1.0;
    }
    double ap = 1, ad = 1;
    step().step_limits(1.0, ap, ad);
    const double mu_aff = step().mean_complementarity(ap, ad);
    const double sigma = std::clamp(std::pow(mu_aff / mu, 3.0), 0.0, 1.0);
    // Mehrotra's centring, kept from collapsing while the stationarity residual is still large.
    const double target = std::max({sigma * mu, 1e-2 * mu * (record_.kkt > 1.0 ? 1.0 : 0.0),
                                    std::min(mu, 1e-3 * stationarity_ * kkt_scale_)});
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.aff_dd_lo = s.dd_lo;
      s.aff_dd_hi = s.dd_hi;
      s.aff_dlam_lo = s.dlam_lo;
      s.aff_dlam_hi = s.dlam_hi;
      s.aff_de = s.de;
      s.aff_deta = s.deta;
      s.aff_dr_lo = s.dr_lo;
      s.aff_dr_hi = s.dr_hi;
      s.aff_dmu_lo = s.dmu_lo;
      s.aff_dmu_hi = s.dmu_hi;
    }
    // Corrector: centred targets with the second-order term.
    const double second_order = corrector ? 1.0 : 0.0;
    const auto tau_u = [&](int k, int side) {
      const Stage& s = stages_[k];
      const Uv& dd = side == 0   ? s.aff_dd_lo
                     : side == 1 ? s.aff_dd_hi
                     : side == 2 ? s.aff_dr_lo
                                 : s.aff_dr_hi;
      const Uv& dl = side == 0   ? s.aff_dlam_lo
                     : side == 1 ? s.aff_dlam_hi
                     : side == 2 ? s.aff_dmu_lo
                                 : s.aff_dmu_hi;
      return (Uv::Constant(target) - second_order * dd.cwiseProduct(dl)).eval();
    };
    const auto tau_s = [&](int k) {
      const Stage& s = stages_[k];
      return (Soft::Constant(target) - second_order * s.aff_de.cwiseProduct(s.aff_deta)).eval();
    };
    step().assemble(tau_u, tau_s, false);
    riccati(false, reg);  // the same factorisation: the regularisation must match
    step().forward(tau_u, tau_s);
    if (!step().step_is_finite()) {
      fail("the Newton step is not finite (ill-conditioned or non-finite problem data)");
      return -1.0;
    }
    // Towards convergence the steps may go closer to the bounds, but never onto them.
    const double fraction = std::clamp(1.0 - mu, settings_.fraction_to_boundary, 1.0 - 1e-8);
    step().step_limits(fraction, ap, ad);
    alpha_dual = ad;
    // The forward pass projects inputs and slacks into the fraction-to-boundary region itself, so
    // the primal step is not cut to the linear step limit (a projected search, as in box-DDP).
    return detail::InteriorPointLineSearch<M>(problem_, in(), stages_, settings_.max_line_search)
        .search(target, fraction);
  }

  // The scale of the regularisation: the cost's own curvature. The barriers' (up to 1e9 at an
  // input on its bound, 1e12 on a chain of active rate bounds) would make every regularisation a
  // gradient step in the states and inputs whose weights are small: an exact Hessian needing any
  // regularisation then alternated between too little and far too much, and the cold starts
  // crept (docs/mpc.md, "The regularisation's scale").
  double hessian_scale() const {
    double m = std::max(1.0, 2.0 * (ms().input_weight + ms().input_rate_weight).maxCoeff());
    for (const Stage& s : stages_) m = std::max(m, s.hxx.maxCoeff());
    return m;
  }

  void fail(std::string why) {
    record_.result.status = Status::failed;
    record_.result.message = std::move(why);
  }

  MpcProblem<M> problem_;
  Settings settings_;
  std::vector<Stage> stages_;      // the primal-dual iterate and its step
  detail::SolveRecord<M> record_;  // the result, the instance, the given start, the residual
  double regularisation_ = 0.0;
  double kkt_scale_ = 1.0;
  double stationarity_ = 0.0;
  bool exact_ = false;
  bool exact_used_ = false;  // in this solve: the switch back to Gauss-Newton has hysteresis
};

// The entry points are defined out of the class, so that they are not inline: an explicit
// instantiation (`template class StructuredSolver<DynamicBicycle>;`) then compiles them, and
// everything they call, once, and `extern template` keeps other translation units from doing it
// again (src/programs/programs/solvers.hpp).

// Defaulted here rather than in the class, so that they are not inline either.
template <VehicleModel M>
StructuredSolver<M>::StructuredSolver(const StructuredSolver&) = default;
template <VehicleModel M>
StructuredSolver<M>::StructuredSolver(StructuredSolver&&) noexcept = default;
template <VehicleModel M>
StructuredSolver<M>& StructuredSolver<M>::operator=(const StructuredSolver&) = default;
template <VehicleModel M>
StructuredSolver<M>& StructuredSolver<M>::operator=(StructuredSolver&&) noexcept = default;
template <VehicleModel M>
StructuredSolver<M>::~StructuredSolver() = default;

template <VehicleModel M>
StructuredSolver<M>::StructuredSolver(MpcProblem<M> problem, Settings settings)
    : problem_(std::move(problem)),
      settings_(settings),
      stages_(problem_.horizon() + 1),
      record_(problem_.horizon()) {
  settings_.validate();
}

template <VehicleModel M>
void StructuredSolver<M>::set_settings(const Settings& s) {
  s.validate();
  settings_ = s;
}

template <VehicleModel M>
const SolveResult<M>& StructuredSolver<M>::solve(const MpcInstance<M>& instance,
                                                 const InputTrajectory<M>& initial_inputs) {
  return record_.from_inputs(
      initial_inputs, horizon(), [&]() -> auto& { return solve(instance, WarmStart::cold); });
}

template <VehicleModel M>
const SolveResult<M>& StructuredSolver<M>::solve(const MpcInstance<M>& instance, WarmStart start) {
  return record_.run(problem_, instance, stages_, [&](Clock::time_point t0) {
    initialise(start);
    iterate(t0);
  });
}

}  // namespace hlmpc
