/// @file
/// Active-set SQP for the MPC: each SQP step's QP solved exactly by a primal-dual active-set
/// method on a Riccati recursion, O(N) per active-set iteration.
#pragma once

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"
#include "hlmpc/solvers/active_set_solver_settings.hpp"
#include "hlmpc/solvers/detail/active_set_line_search.hpp"
#include "hlmpc/solvers/detail/active_set_qp.hpp"
#include "hlmpc/solvers/detail/active_set_residual.hpp"
#include "hlmpc/solvers/detail/solve_frame.hpp"
#include "hlmpc/solvers/detail/stage_terms.hpp"
#include "hlmpc/solvers/structured_solver.hpp"

namespace hlmpc {

/// An SQP solver whose steps solve their QP exactly, for warm-started closed loops whose optima
/// are bang-bang.
///
/// Every iterate is a rollout of its inputs, so the dynamics hold exactly and only the inputs are
/// unknowns. Each SQP iteration linearises the dynamics once (with the exact Hessian near a
/// solution, Gauss-Newton far from it) and solves the QP in the input steps by a primal-dual
/// active-set method: with the active input bounds fixed, one Riccati recursion gives the step
/// and the bounds' multipliers; bounds that the step violates join the active set, bounds whose
/// multiplier has the wrong sign leave it, until the set repeats. The active set carries over
/// between SQP iterations and, shifted, between closed-loop solves, so a warm solve typically
/// needs one or two recursions per iteration. The road bounds keep their exact L1 penalty: a bound
/// the QP finds active is held by an augmented-Lagrangian term, and one whose multiplier would
/// exceed the penalty is paid for instead. A nonlinear forward pass with the Riccati feedback and
/// a backtracking search on the exact-penalty cost globalise the steps.
///
/// With `real_time_iteration` it takes one such step per solve, like acados' SQP-RTI with an
/// exactly solved QP. All storage is sized in the constructor: `solve()` does not allocate on
/// the success path.
///
/// @code
/// hlmpc::MpcProblem<hlmpc::DynamicBicycle> problem;
/// hlmpc::ActiveSetSolver<hlmpc::DynamicBicycle> solver(problem);
/// const auto& r = solver.solve(instance);
/// const auto& next = solver.solve(instance_one_step_later, hlmpc::WarmStart::shifted);
/// @endcode
template <VehicleModel M>
class ActiveSetSolver {
 public:
  using Model = M;                           ///< the vehicle model
  using Settings = ActiveSetSolverSettings;  ///< solver settings

  /// A solver for `problem`, with storage for its horizon.
  explicit ActiveSetSolver(MpcProblem<M> problem, Settings settings = {});
  /// Copies, with the other solver's storage and last solution (its warm start).
  ActiveSetSolver(const ActiveSetSolver& other);
  /// Moves.
  ActiveSetSolver(ActiveSetSolver&& other) noexcept;
  /// Copy-assigns.
  ActiveSetSolver& operator=(const ActiveSetSolver& other);
  /// Move-assigns.
  ActiveSetSolver& operator=(ActiveSetSolver&& other) noexcept;
  ~ActiveSetSolver();  ///< Releases the storage.

  /// The problem.
  const MpcProblem<M>& problem() const { return problem_; }
  /// The settings.
  const Settings& settings() const { return settings_; }
  /// Replaces the settings (validated).
  void set_settings(const Settings& s);
  /// The result of the last solve.
  const SolveResult<M>& result() const { return record_.result; }
  /// Riccati recursions (active-set iterations) of the last solve, over all its SQP iterations.
  int riccati_recursions() const { return qp_.recursions(); }
  /// Forgets the previous solution: the next warm start falls back to a cold one.
  void reset() { record_.has_solution = false; }

  /// Solves one instance from a cold start at the given inputs, for example another solver's
  /// solution: the SQP starts there (projected into the bounds; inputs within 1e-5 of the range
  /// of a bound start on it), without the interior point, which it falls back to as a warm start
  /// does. Throws hlmpc::invalid_argument on a non-finite entry or a trajectory of the wrong size.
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
  using Stage = detail::ActiveSetStage<M>;
  using Xv = typename Stage::Xv;
  using Uv = typename Stage::Uv;
  using Bound = detail::Bound;
  using Road = detail::Road;

  const MpcSettings<M>& ms() const { return problem_.settings(); }
  const MpcInstance<M>& in() const { return *record_.instance; }
  int horizon() const { return problem_.horizon(); }
  bool solve_qp(double regularisation) {
    return qp_.solve(ms(), in().u_prev, stages_, {hessian_scale_, kkt_scale_, exact_},
                     regularisation);
  }

  static StructuredSolverSettings cold_settings(const Settings& s) {
    StructuredSolverSettings c;
    c.tolerance = s.tolerance;
    c.deadline = s.deadline;
    c.max_iterations = s.cold_start_iterations;
    return c;
  }

  // The interior-point cold start: centred steps first, then, if they have not converged, the
  // corrector's from the start again, within what is left of the deadline. A warm solve that
  // restarts cold takes the corrector's directly: its problems are the hard ones, on which the
  // centred steps stall.
  const SolveResult<M>& interior_point_start(bool restart) {
    StructuredSolverSettings c = cold_settings(settings_);
    if (settings_.cold_start_centred_iterations > 0 && !restart) {
      StructuredSolverSettings centred = c;
      centred.second_order_correction = false;
      centred.max_iterations = settings_.cold_start_centred_iterations;
      cold_solver_.set_settings(centred);
      const SolveResult<M>& r = cold_solver_.solve(in());
      cold_iterations_ += r.iterations;
      c.deadline -= std::chrono::duration<double>(Clock::now() - t0_).count();
      if (r.status == Status::converged || c.deadline <= 0) return r;
    }
    cold_solver_.set_settings(c);
    const SolveResult<M>& r = cold_solver_.solve(in());
    cold_iterations_ += r.iterations;
    return r;
  }

  // ---------------------------------------------------------------- start point
  void initialise(WarmStart start, bool restart = false) {
    const int n = horizon();
    const bool warm = record_.has_solution && start != WarmStart::cold;
    warm_started_ = warm || record_.initial_inputs != nullptr;
    bool seeded = false;
    seeded_ = false;
    if (!warm && record_.initial_inputs != nullptr) {
      // A given start is treated as a seed: the SQP starts there, its inputs on (or within 1e-5
      // of the range of) a bound fixed there.
      for (int k = 0; k < n; ++k) stages_[k].u = record_.initial_inputs->col(k);
      seeded = true;
    } else if (!warm && settings_.cold_start == Settings::ColdStart::interior_point) {
      const SolveResult<M>& r = interior_point_start(restart);
      if (r.usable()) {
        for (int k = 0; k < n; ++k) stages_[k].u = r.u.col(k);
        seeded = true;
        seeded_ = true;
      }
    }
    if (warm && start == WarmStart::shifted) {
      for (int k = 0; k < n; ++k) {
        Stage& s = stages_[k];
        const Stage& t = stages_[k + 1];
        s.road = t.road;
        s.eta = t.eta;
        if (k + 1 < n) {
          s.u = t.u;
          s.bound = t.bound;
          s.rate = t.rate;
          s.rate_eta = t.rate_eta;
          s.rate_stiffness = t.rate_stiffness;
        }
      }
    }
    // An interior-point solution lies just inside the bounds it touches: those inputs start on
    // the bound, fixed; the active-set iterations free any that should not be.
    const double snap = seeded ? 1e-5 : 0.0;
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      if (!warm) {
        if (!seeded) s.u.setZero();
        s.bound.fill(Bound::free);
      }
      s.u = s.u.cwiseMax(ms().input_lower).cwiseMin(ms().input_upper);
      for (int i = 0; i < nu; ++i) {
        const double lo = ms().input_lower(i), hi = ms().input_upper(i), margin = snap * (hi - lo);
        if (s.u(i) <= lo + margin) {
          s.u(i) = lo;
          s.bound[i] = Bound::lower;
        } else if (s.u(i) >= hi - margin) {
          s.u(i) = hi;
          s.bound[i] = Bound::upper;
        }
      }
    }
    if (ms().has_input_rate_bounds()) {
      project_rates(warm);
      if (seeded) hold_seed_rates(snap);
    }
    stages_[0].x = in().x0;
    for (int k = 0; k < n; ++k) {
      stages_[k + 1].x = problem_.model().step(Xv(stages_[k].x), Uv(stages_[k].u), ms().dt);
    }
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.tracking_weight = problem_.tracking_weight(in(), k);
      if (warm) continue;
      constexpr double on_bound = 1e-6;  // [m]
      const double above = s.x(iy) - ms().lateral_max, below = ms().lateral_min - s.x(iy);
      s.road = above > on_bound    ? Road::above
               : below > on_bound  ? Road::below
               : above > -on_bound ? (seeded ? Road::at_upper : Road::above)
               : below > -on_bound ? (seeded ? Road::at_lower : Road::below)
                                   : Road::inside;
      s.eta = s.road == Road::above || s.road == Road::below ? ms().road_penalty : 0.0;
    }
    stages_[0].road = Road::inside;
    stages_[0].eta = 0;
  }

  // The start's inputs projected, stage by stage, into the rate bounds after the projected input
  // before; an input moved off its bound is freed. A cold start holds no rate bound yet (but see
  // hold_seed_rates).
  void project_rates(bool warm) {
    const int n = horizon();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      const Uv before = k == 0 ? in().u_prev : stages_[k - 1].u;
      const Uv u = ms().project_input(s.u, before);
      for (int i = 0; i < nu; ++i) {
        if (u(i) != s.u(i)) s.bound[i] = Bound::free;
        if (!warm) {
          s.rate[i] = Bound::free;
          s.rate_eta(i) = 0;
          s.rate_stiffness(i) = 0;
        }
      }
      s.u = u;
    }
  }

  // A seed's free inputs whose rate lies within `snap` of the rate range of a bound start on that
  // bound, held exactly, as its inputs near an input bound are: from the interior point's
  // solution, whose active rate bounds it leaves just inside, the primal method would otherwise
  // add them one recursion at a time (about 50 per cold solve on the lane changes, against 2-3).
  // Only the rates on a bound to the seed's precision: holding those merely near one made cold
  // solves slower (the primal method then released most).
  void hold_seed_rates(double snap) {
    const int n = horizon();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      const Uv before = k == 0 ? in().u_prev : stages_[k - 1].u;
      for (int i = 0; i < nu; ++i) {
        const double lo = ms().input_rate_lower(i), hi = ms().input_rate_upper(i);
        if (s.bound[i] != Bound::free || (!std::isfinite(lo) && !std::isfinite(hi))) continue;
        const double band = snap * ms().dt * ms().input_rate_range(i), rate = s.u(i) - before(i);
        const double on_upper = before(i) + ms().dt * hi, on_lower = before(i) + ms().dt * lo;
        if (std::isfinite(hi) && std::abs(rate - ms().dt * hi) <= band &&
            on_upper <= ms().input_upper(i)) {
          s.rate[i] = Bound::upper;
          s.u(i) = on_upper;
        } else if (std::isfinite(lo) && std::abs(rate - ms().dt * lo) <= band &&
                   on_lower >= ms().input_lower(i)) {
          s.rate[i] = Bound::lower;
          s.u(i) = on_lower;
        }
      }
    }
  }

  // ---------------------------------------------------------------- main loop
  void iterate(Clock::time_point t0) {
    const int cap = settings_.real_time_iteration ? 1 : settings_.max_iterations;
    regularisation_ = 0.0;
    record_.result.status = Status::max_iterations;
    record_.result.iterations = cold_iterations_;
    int sqp = 0;
    bool restarted = false;
    // A warm (or given) start that stalls, has not converged after cold_restart_after
    // iterations, or has used half the recursion budget, is abandoned once for the
    // interior-point cold start: the shifted active set can be far from the new one after a
    // sharp manoeuvre, and the primal method then changes it one bound per recursion.
    const auto may_restart = [&](int since_start, bool stalled) {
      return warm_started_ && !restarted && !settings_.real_time_iteration &&
             settings_.cold_start == Settings::ColdStart::interior_point &&
             settings_.cold_restart_after > 0 &&
             (stalled || since_start >= settings_.cold_restart_after);
    };
    const auto restart = [&] {
      restarted = true;
      regularisation_ = 0.0;
      record_.result.status = Status::max_iterations;
      record_.result.message.clear();
      record_.initial_inputs = nullptr;  // a given start is abandoned as a warm one is
      initialise(WarmStart::cold, true);
      record_.result.iterations = cold_iterations_ + sqp;
    };
    for (int since_start = 0;; ++since_start) {
      if (!linearise()) return;
      cost_derivatives();
      record_.kkt = kkt_residual();
      if (record_.kkt <= settings_.tolerance) {
        record_.result.status = Status::converged;
        return;
      }
      if (sqp >= cap) {
        record_.result.status = Status::max_iterations;
        record_.result.message = "iteration cap reached";
        return;
      }
      if (std::chrono::duration<double>(Clock::now() - t0).count() >= settings_.deadline) {
        record_.result.status = Status::deadline;
        record_.result.message = "deadline reached";
        return;
      }
      if (may_restart(since_start, 2 * qp_.recursions() >= settings_.max_recursions)) {
        restart();
        since_start = -1;
        continue;
      }
      if (!sqp_step()) {
        if (may_restart(since_start, true)) {
          restart();
          since_start = -1;
          continue;
        }
        // Seeded by the interior point and then failed: its solution is still a good answer.
        if (record_.result.status == Status::failed && seeded_) adopt_interior_point();
        return;
      }
      if (qp_.recursions() >= settings_.max_recursions) {
        record_.result.status = Status::max_iterations;
        record_.result.message = "Riccati recursion budget reached";
        return;
      }
      ++sqp;
      record_.result.iterations = cold_iterations_ + sqp;
    }
  }

  // The dynamics' Jacobians at the current iterate (a rollout, so there are no defects).
  bool linearise() {
    const int n = horizon();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      problem_.model().jacobians(s.x, s.u, ms().dt, s.a, s.b);
      if (!s.x.allFinite() || !s.a.allFinite() || !s.b.allFinite()) {
        fail("the model returned a non-finite value at stage " + std::to_string(k));
        return false;
      }
    }
    if (!stages_[n].x.allFinite()) {
      fail("the model returned a non-finite value at stage " + std::to_string(n - 1));
      return false;
    }
    return true;
  }

  // Cost gradient and (diagonal, exact) Hessian at every stage, and the Hessian's scale.
  void cost_derivatives() {
    detail::stage_cost_derivatives(ms(), in(), stages_);
    hessian_scale_ = 1.0;
    for (Stage& s : stages_) {
      hessian_scale_ = std::max({hessian_scale_, s.hxx.maxCoeff(), s.huu.maxCoeff()});
      s.huu_cost = s.huu;
      s.hvv_cost = s.hvv;
    }
  }

  // The first-order residual of the iterate (detail/active_set_residual.hpp), which leaves the
  // costates for the exact Hessian.
  double kkt_residual() {
    const detail::ActiveSetResidual r = detail::active_set_residual(ms(), in().u_prev, stages_);
    kkt_scale_ = r.scale;
    return r.residual;
  }

  // Curvature of the dynamics weighted by the costates (as the structured solver's exact
  // Hessian).
  void dynamics_curvature() {
    detail::stage_dynamics_curvature(problem_.model(), ms().dt, stages_);
  }

  bool step_is_finite() const {
    for (const Stage& s : stages_) {
      if (!s.dx.allFinite() || !s.du.allFinite() || !s.gain.allFinite()) return false;
    }
    return true;
  }

  // One SQP step: QP by active set, then a line search along the nonlinear forward pass.
  bool sqp_step() {
    // Far from a solution the costates are poor and the exact Hessian strongly indefinite:
    // Gauss-Newton until the residual falls below exact_hessian_below.
    const bool want_exact = settings_.hessian == Settings::Hessian::exact &&
                            record_.kkt < settings_.exact_hessian_below;
    if (want_exact) dynamics_curvature();
    // Levenberg-Marquardt safeguard of the exact Hessian: a step without decrease is recomputed
    // with a larger regularisation; after a few, with the Gauss-Newton Hessian.
    constexpr int exact_attempts = 3;
    for (int attempt = 0;; ++attempt) {
      exact_ = want_exact && attempt <= exact_attempts;
      double reg = exact_ ? regularisation_ : 0.0;
      while (!solve_qp(reg)) {
        reg = std::max(1e-6 * hessian_scale_, 10.0 * reg);
        if (reg > 1e12 * hessian_scale_) {
          if (!exact_) {
            fail("the reduced input Hessian is not positive definite, even regularised");
            return false;
          }
          exact_ = false;
          reg = 0.0;
        }
      }
      if (exact_) regularisation_ = reg;
      if (!step_is_finite()) {
        fail("the SQP step is not finite (ill-conditioned or non-finite problem data)");
        return false;
      }
      detail::ActiveSetLineSearch<M> search(problem_, in(), stages_, settings_.max_line_search);
      const double alpha = search.search(search.slope());
      if (alpha > 0) {
        apply();
        if (exact_ && alpha == 1.0) regularisation_ *= 0.1;
        if (regularisation_ < 1e-9 * hessian_scale_) regularisation_ = 0.0;
        return true;
      }
      if (!exact_) {
        record_.result.status = Status::max_iterations;
        record_.result.message = "stalled: no decrease along the SQP step";
        return false;
      }
      regularisation_ = std::max(1e-6 * hessian_scale_, 10.0 * regularisation_);
    }
  }

  void apply() {
    const int n = horizon();
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.x = s.x_trial;
      if (k < n) s.u = s.u_trial;
    }
  }

  // Replaces the iterate by the interior point's solution of this solve (after an active-set step
  // failed numerically), with its status and residual.
  void adopt_interior_point() {
    const SolveResult<M>& r = cold_solver_.result();
    const int n = horizon();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      s.u = r.u.col(k);
      s.x = r.x.col(k);
      for (int i = 0; i < nu; ++i) {
        s.bound[i] = s.u(i) == ms().input_lower(i)   ? Bound::lower
                     : s.u(i) == ms().input_upper(i) ? Bound::upper
                                                     : Bound::free;
        s.rate[i] = Bound::free;
        s.rate_eta(i) = 0;
        s.rate_stiffness(i) = 0;
      }
    }
    stages_[n].x = r.x.col(n);
    record_.kkt = r.kkt_residual;
    record_.result.status =
        r.status == Status::converged ? Status::converged : Status::max_iterations;
    record_.result.message = "an active-set step failed (" + record_.result.message +
                             "); this is the interior point's solution";
  }

  void fail(std::string why) {
    record_.result.status = Status::failed;
    record_.result.message = std::move(why);
  }

  MpcProblem<M> problem_;
  Settings settings_;
  detail::ActiveSetQp<M> qp_;        // the QP of each SQP step
  std::vector<Stage> stages_;        // the iterate, its active set and its step
  StructuredSolver<M> cold_solver_;  // the interior-point cold start
  int cold_iterations_ = 0;          // the interior point's, in this solve
  bool warm_started_ = false;        // from a previous solution or given inputs: may restart cold
  bool seeded_ = false;              // this solve started from the interior point's solution
  Clock::time_point t0_;             // when this solve started
  detail::SolveRecord<M> record_;    // the result, the instance, the given start, the residual
  double regularisation_ = 0.0;
  double kkt_scale_ = 1.0;      // of the dual tolerance: the multipliers' typical size
  double hessian_scale_ = 1.0;  // the largest cost Hessian entry
  bool exact_ = false;          // the current step uses the exact Hessian
};

// Out of the class, so not inline: compiled once by an explicit instantiation (see
// structured_solver.hpp).

// Defaulted here rather than in the class, so that they are not inline either.
template <VehicleModel M>
ActiveSetSolver<M>::ActiveSetSolver(const ActiveSetSolver&) = default;
template <VehicleModel M>
ActiveSetSolver<M>::ActiveSetSolver(ActiveSetSolver&&) noexcept = default;
template <VehicleModel M>
ActiveSetSolver<M>& ActiveSetSolver<M>::operator=(const ActiveSetSolver&) = default;
template <VehicleModel M>
ActiveSetSolver<M>& ActiveSetSolver<M>::operator=(ActiveSetSolver&&) noexcept = default;
template <VehicleModel M>
ActiveSetSolver<M>::~ActiveSetSolver() = default;

template <VehicleModel M>
ActiveSetSolver<M>::ActiveSetSolver(MpcProblem<M> problem, Settings settings)
    : problem_(std::move(problem)),
      settings_((settings.validate(), settings)),
      qp_(settings.max_qp_iterations, settings.road_stiffness),
      stages_(problem_.horizon() + 1),
      cold_solver_(problem_, cold_settings(settings)),
      record_(problem_.horizon()) {}

template <VehicleModel M>
void ActiveSetSolver<M>::set_settings(const Settings& s) {
  s.validate();
  settings_ = s;
  qp_.set_options(s.max_qp_iterations, s.road_stiffness);
  cold_solver_.set_settings(cold_settings(s));
}

template <VehicleModel M>
const SolveResult<M>& ActiveSetSolver<M>::solve(const MpcInstance<M>& instance,
                                                const InputTrajectory<M>& initial_inputs) {
  return record_.from_inputs(
      initial_inputs, horizon(), [&]() -> auto& { return solve(instance, WarmStart::cold); });
}

template <VehicleModel M>
const SolveResult<M>& ActiveSetSolver<M>::solve(const MpcInstance<M>& instance, WarmStart start) {
  return record_.run(problem_, instance, stages_, [&](Clock::time_point t0) {
    t0_ = t0;
    qp_.reset_recursions();
    cold_iterations_ = 0;
    initialise(start);
    iterate(t0);
  });
}

}  // namespace hlmpc
