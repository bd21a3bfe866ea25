/// @file
/// Active-set SQP for the MPC: each SQP step's QP solved exactly by a primal-dual active-set
/// method on a Riccati recursion, O(N) per active-set iteration.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"
#include "hlmpc/solvers/active_set_solver_settings.hpp"
#include "hlmpc/solvers/stage_terms.hpp"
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
  explicit ActiveSetSolver(MpcProblem<M> problem, Settings settings = {})
      : problem_(std::move(problem)),
        settings_(settings),
        cold_solver_(problem_, cold_settings(settings)) {
    settings_.validate();
    const int n = problem_.horizon();
    stages_.resize(n + 1);
    result_.x.resize(M::nx, n + 1);
    result_.u.resize(M::nu, n);
  }

  /// The problem.
  const MpcProblem<M>& problem() const { return problem_; }
  /// The settings.
  const Settings& settings() const { return settings_; }
  /// Replaces the settings (validated).
  void set_settings(const Settings& s) {
    s.validate();
    settings_ = s;
    cold_solver_.set_settings(cold_settings(s));
  }
  /// The result of the last solve.
  const SolveResult<M>& result() const { return result_; }
  /// Riccati recursions (active-set iterations) of the last solve, over all its SQP iterations.
  int riccati_recursions() const { return recursions_; }
  /// Forgets the previous solution: the next warm start falls back to a cold one.
  void reset() { has_solution_ = false; }

  /// Solves one instance; throws hlmpc::invalid_argument on a non-finite or negative entry.
  /// Non-convergence and numerical failure are statuses of the returned result.
  const SolveResult<M>& solve(const MpcInstance<M>& instance, WarmStart start = WarmStart::cold) {
    instance.validate();
    const auto t0 = Clock::now();
    in_ = &instance;
    result_.message.clear();
    recursions_ = 0;
    cold_iterations_ = 0;
    detail::guarded_solve(
        result_, t0, has_solution_,
        [&] {
          initialise(start);
          iterate(t0);
        },
        [&] { has_solution_ = detail::finish_result(problem_, *in_, stages_, kkt_, t0, result_); });
    return result_;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr int nx = M::nx;
  static constexpr int nu = M::nu;
  static constexpr int na = nx + nu;  // augmented state [x_k; u_{k-1}]
  static constexpr int iy = M::lateral_position_index;
  using Xv = Eigen::Matrix<double, nx, 1>;
  using Uv = Eigen::Matrix<double, nu, 1>;
  using Zv = Eigen::Matrix<double, na, 1>;
  using Pm = Eigen::Matrix<double, na, na>;
  using Um = Eigen::Matrix<double, nu, nu>;
  using Uz = Eigen::Matrix<double, nu, na>;

  enum class Bound : signed char { free, lower, upper };
  // Road bound of a stage in the QP: not binding, held at a bound (multiplier in [0, rho]), or
  // crossed and paid for (multiplier rho).
  enum class Road : signed char { inside, at_upper, above, at_lower, below };

  struct Stage {
    // Iterate: x_k (k = 0..N, a rollout of the inputs) and u_k (k < N).
    Xv x = Xv::Zero();
    Uv u = Uv::Zero();
    // Active set, and the road multiplier estimate (magnitude) of stages 1..N.
    std::array<Bound, nu> bound{};
    Road road = Road::inside;
    double eta = 0;
    // Linearisation x_{k+1} ~ f(x_k, u_k) + A dx + B du.
    StateJacobian<M> a;
    InputJacobian<M> b;
    // Cost gradient and diagonal Hessian; u_{k-1} enters through the input-rate term.
    Xv gx_cost = Xv::Zero();
    Uv gu_cost = Uv::Zero(), gv_cost = Uv::Zero();
    Xv hxx = Xv::Zero();
    Uv hvv = Uv::Zero(), huu = Uv::Zero();
    // Costate of x_{k+1} and the dynamics' curvature weighted by it (exact Hessian).
    Xv costate = Xv::Zero();
    Eigen::Matrix<double, nx, nx> curv_xx = Eigen::Matrix<double, nx, nx>::Zero();
    Eigen::Matrix<double, nu, nx> curv_ux = Eigen::Matrix<double, nu, nx>::Zero();
    Um curv_uu = Um::Zero();
    // QP: state gradient and Hessian diagonal with the road terms, the Riccati blocks (before the
    // active bounds are eliminated), the value function and the affine policy.
    Xv qx = Xv::Zero(), hx = Xv::Zero();
    Um quu = Um::Zero();
    Uz quz = Uz::Zero();
    Uv qu = Uv::Zero();
    Pm p_mat = Pm::Zero();
    Zv p_vec = Zv::Zero();
    Uz gain = Uz::Zero();
    Uv feedforward = Uv::Zero();
    // QP step and the input-bound multipliers' sign test (the QP Lagrangian's input gradient).
    Xv dx = Xv::Zero();
    Uv du = Uv::Zero();
    Uv input_gradient = Uv::Zero();
    Uv du_qp = Uv::Zero();  // the active-set method's current (feasible) point
    Xv dx_qp = Xv::Zero();
    // Trial point of the line search.
    Xv x_trial = Xv::Zero();
    Uv u_trial = Uv::Zero();
    // Diagonal of the tracking weight at this stage, for the current instance.
    Xv tracking_weight = Xv::Zero();
  };

  static constexpr double road_tolerance = 1e-9;  // [m]

  static StructuredSolverSettings cold_settings(const Settings& s) {
    StructuredSolverSettings c;
    c.tolerance = s.tolerance;
    c.deadline = s.deadline;
    return c;
  }

  const MpcSettings<M>& ms() const { return problem_.settings(); }
  int horizon() const { return problem_.horizon(); }

  // ---------------------------------------------------------------- start point
  void initialise(WarmStart start) {
    const int n = horizon();
    const bool warm = has_solution_ && start != WarmStart::cold;
    warm_started_ = warm;
    bool seeded = false;
    seeded_ = false;
    if (!warm && settings_.cold_start == Settings::ColdStart::interior_point) {
      const SolveResult<M>& r = cold_solver_.solve(*in_);
      cold_iterations_ += r.iterations;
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
    stages_[0].x = in_->x0;
    for (int k = 0; k < n; ++k) {
      stages_[k + 1].x = problem_.model().step(Xv(stages_[k].x), Uv(stages_[k].u), ms().dt);
    }
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.tracking_weight = problem_.tracking_weight(*in_, k);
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

  // ---------------------------------------------------------------- main loop
  void iterate(Clock::time_point t0) {
    const int cap = settings_.real_time_iteration ? 1 : settings_.max_iterations;
    regularisation_ = 0.0;
    result_.status = Status::max_iterations;
    result_.iterations = cold_iterations_;
    int sqp = 0;
    bool restarted = false;
    // A warm start that stalls, or has not converged after cold_restart_after iterations, is
    // abandoned once for the interior-point cold start: the shifted active set can be far from
    // the new one after a sharp manoeuvre, and the primal method then changes it one bound per
    // recursion.
    const auto may_restart = [&](int since_start, bool stalled) {
      return warm_started_ && !restarted && !settings_.real_time_iteration &&
             settings_.cold_start == Settings::ColdStart::interior_point &&
             settings_.cold_restart_after > 0 &&
             (stalled || since_start >= settings_.cold_restart_after);
    };
    const auto restart = [&] {
      restarted = true;
      regularisation_ = 0.0;
      result_.status = Status::max_iterations;
      result_.message.clear();
      initialise(WarmStart::cold);
      result_.iterations = cold_iterations_ + sqp;
    };
    for (int since_start = 0;; ++since_start) {
      if (!linearise()) return;
      cost_derivatives();
      kkt_ = kkt_residual();
      if (kkt_ <= settings_.tolerance) {
        result_.status = Status::converged;
        return;
      }
      if (sqp >= cap) {
        result_.status = Status::max_iterations;
        result_.message = "iteration cap reached";
        return;
      }
      if (std::chrono::duration<double>(Clock::now() - t0).count() >= settings_.deadline) {
        result_.status = Status::deadline;
        result_.message = "deadline reached";
        return;
      }
      if (may_restart(since_start, false)) {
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
        if (result_.status == Status::failed && seeded_) adopt_interior_point();
        return;
      }
      if (recursions_ >= settings_.max_recursions) {
        result_.status = Status::max_iterations;
        result_.message = "Riccati recursion budget reached";
        return;
      }
      ++sqp;
      result_.iterations = cold_iterations_ + sqp;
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
    detail::stage_cost_derivatives(ms(), *in_, stages_);
    hessian_scale_ = 1.0;
    for (const Stage& s : stages_) {
      hessian_scale_ = std::max({hessian_scale_, s.hxx.maxCoeff(), s.huu.maxCoeff()});
    }
  }

  // Signed road multiplier of a stage at the current iterate: rho where a bound is crossed, the
  // QP's estimate where the iterate sits on a bound the QP holds, zero inside.
  double road_multiplier(const Stage& s) const {
    constexpr double band = 1e-8;  // [m]
    const double rho = ms().road_penalty;
    const double above = s.x(iy) - ms().lateral_max, below = ms().lateral_min - s.x(iy);
    if (above > band) return rho;
    if (below > band) return -rho;
    if (above >= -band) {
      return s.road == Road::above      ? rho
             : s.road == Road::at_upper ? std::clamp(s.eta, 0.0, rho)
                                        : 0.0;
    }
    if (below >= -band) {
      return s.road == Road::below      ? -rho
             : s.road == Road::at_lower ? -std::clamp(s.eta, 0.0, rho)
                                        : 0.0;
    }
    return 0.0;
  }

  // First-order residual of the iterate, scaled as the structured solver's (docs/mpc.md): the
  // projected input gradient of the reduced problem, from one adjoint recursion that also leaves
  // the costates for the exact Hessian.
  double kkt_residual() {
    const int n = horizon();
    double stationarity = 0, multipliers = 0;
    int count = 0;
    Xv lam_x = stages_[n].gx_cost;
    lam_x(iy) += road_multiplier(stages_[n]);
    Uv lam_v = Uv::Zero();
    for (int k = n - 1; k >= 0; --k) {
      Stage& s = stages_[k];
      s.costate = lam_x;
      const Uv g = s.gu_cost + s.b.transpose() * lam_x + lam_v;
      for (int i = 0; i < nu; ++i) {
        if (s.u(i) <= ms().input_lower(i)) {
          stationarity = std::max(stationarity, -g(i));
          multipliers += std::abs(g(i));
        } else if (s.u(i) >= ms().input_upper(i)) {
          stationarity = std::max(stationarity, g(i));
          multipliers += std::abs(g(i));
        } else {
          stationarity = std::max(stationarity, std::abs(g(i)));
        }
      }
      multipliers += lam_x.cwiseAbs().sum() + std::abs(road_multiplier(stages_[k + 1]));
      count += 2 * nu + nx + 4;
      if (k > 0) {
        Xv gx = s.gx_cost;
        gx(iy) += road_multiplier(s);
        lam_x = gx + s.a.transpose() * lam_x;
        lam_v = s.gv_cost;
      }
    }
    kkt_scale_ = std::max(100.0, multipliers / std::max(count, 1)) / 100.0;
    return stationarity / kkt_scale_;
  }

  // Curvature of the dynamics weighted by the costates (as the structured solver's exact
  // Hessian).
  void dynamics_curvature() {
    detail::stage_dynamics_curvature(problem_.model(), ms().dt, stages_);
  }

  double road_stiffness() const { return settings_.road_stiffness * hessian_scale_; }

  // The QP's state gradient and Hessian diagonal: the cost's, plus the road terms of the active
  // set (a crossed bound costs rho per metre; a held one has an augmented-Lagrangian term).
  void road_terms() {
    const int n = horizon();
    const double rho = ms().road_penalty, w = road_stiffness();
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.qx = s.gx_cost;
      s.hx = s.hxx;
      if (k == 0) continue;
      switch (s.road) {
        case Road::inside:
          break;
        case Road::above:
          s.qx(iy) += rho;
          break;
        case Road::below:
          s.qx(iy) -= rho;
          break;
        case Road::at_upper:
          s.qx(iy) += s.eta + w * (s.x(iy) - ms().lateral_max);
          s.hx(iy) += w;
          break;
        case Road::at_lower:
          s.qx(iy) -= s.eta + w * (ms().lateral_min - s.x(iy));
          s.hx(iy) += w;
          break;
      }
    }
  }

  // Riccati recursion of the QP with the active input bounds fixed at their bounds; the policy
  // du_k = K_k dz_k + k_k has zero feedback in the fixed inputs. `regularisation` is added to the
  // input and state Hessians. Returns false when a reduced input Hessian is not positive definite.
  bool riccati(double regularisation) {
    const int n = horizon();
    {
      Stage& t = stages_[n];
      t.p_mat.setZero();
      t.p_mat.template topLeftCorner<nx, nx>().diagonal() = t.hx;
      t.p_vec.setZero();
      t.p_vec.template head<nx>() = t.qx;
    }
    for (int k = n - 1; k >= 0; --k) {
      Stage& s = stages_[k];
      const Stage& t = stages_[k + 1];
      const auto pxx = t.p_mat.template topLeftCorner<nx, nx>();
      const auto pvx = t.p_mat.template bottomLeftCorner<nu, nx>();
      const auto pvv = t.p_mat.template bottomRightCorner<nu, nu>();
      const Zv& y = t.p_vec;
      const Eigen::Matrix<double, nu, nx> bp = s.b.transpose() * pxx + pvx;
      const Um pvx_b = pvx * s.b;
      s.quu = bp * s.b + pvx_b.transpose() + pvv;
      s.quu.diagonal() += s.huu;
      s.quz.template leftCols<nx>() = bp * s.a;
      s.quz.template rightCols<nu>().setZero();
      s.quz.template rightCols<nu>().diagonal() = -s.hvv;
      if (exact_) {
        s.quu += s.curv_uu;
        s.quz.template leftCols<nx>() += s.curv_ux;
      }
      s.quu.diagonal().array() += regularisation;
      s.qu = s.gu_cost + s.b.transpose() * y.template head<nx>() + y.template tail<nu>();
      // Eliminate the fixed inputs: their rows become du_i = delta_i, their columns move to the
      // right-hand side.
      Um reduced = s.quu;
      Uz rz = s.quz;
      Uv rq = s.qu;
      for (int i = 0; i < nu; ++i) {
        if (s.bound[i] == Bound::free) continue;
        const double delta =
            (s.bound[i] == Bound::lower ? ms().input_lower(i) : ms().input_upper(i)) - s.u(i);
        rq += s.quu.col(i) * delta;
      }
      for (int i = 0; i < nu; ++i) {
        if (s.bound[i] == Bound::free) continue;
        const double delta =
            (s.bound[i] == Bound::lower ? ms().input_lower(i) : ms().input_upper(i)) - s.u(i);
        reduced.row(i).setZero();
        reduced.col(i).setZero();
        reduced(i, i) = 1.0;
        rz.row(i).setZero();
        rq(i) = -delta;
      }
      if (Eigen::LLT<Um>(reduced).info() != Eigen::Success) return false;
      // The fixed-size inverse is closed-form for small nu, far cheaper than triangular solves.
      const Um inverse = reduced.inverse();
      s.gain.noalias() = -inverse * rz;
      s.feedforward.noalias() = -inverse * rq;
      if (k > 0) {
        // Value function of the closed loop under the policy. In the free rows the policy is
        // stationary and the fixed rows have no feedback, so the cross terms K' (Quu K + Quz) and
        // K' (Quu k + qu) vanish, as without bounds.
        Pm& p = s.p_mat;
        p.setZero();
        p.template topLeftCorner<nx, nx>() = s.a.transpose() * pxx * s.a;
        p.template topLeftCorner<nx, nx>().diagonal() += s.hx;
        if (exact_) p.template topLeftCorner<nx, nx>() += s.curv_xx;
        p.template topLeftCorner<nx, nx>().diagonal().array() += regularisation;
        p.template bottomRightCorner<nu, nu>().diagonal() = s.hvv;
        p.noalias() += s.quz.transpose() * s.gain;
        for (int i = 0; i < na; ++i) {
          for (int j = i + 1; j < na; ++j) p(i, j) = p(j, i);  // symmetric to round-off
        }
        s.p_vec.template head<nx>() = s.qx + s.a.transpose() * y.template head<nx>();
        s.p_vec.template tail<nu>() = s.gv_cost;
        s.p_vec.noalias() += s.quz.transpose() * s.feedforward;
      }
    }
    return true;
  }

  // Forward pass of the QP: the step, and the input gradient of the QP's Lagrangian (minus the
  // bound multipliers), whose sign tests the fixed inputs.
  void forward() {
    const int n = horizon();
    Zv dz = Zv::Zero();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      s.dx = dz.template head<nx>();
      s.du = s.gain * dz + s.feedforward;
      s.input_gradient = s.quu * s.du + s.quz * dz + s.qu;
      Zv next;
      next.template head<nx>() = s.a * s.dx + s.b * s.du;
      next.template tail<nu>() = s.du;
      dz = next;
    }
    stages_[n].dx = dz.template head<nx>();
  }

  double bound_step(const Stage& s, int i) const {
    return (s.bound[i] == Bound::lower ? ms().input_lower(i) : ms().input_upper(i)) - s.u(i);
  }

  // Frees fixed inputs whose multiplier has the wrong sign: all of them the first time in a QP,
  // then only the most negative one (which guarantees progress when the first release does not).
  bool release_inputs(bool first) {
    const int n = horizon();
    const double dual_tol = 1e-8 * kkt_scale_;
    int worst_k = -1, worst_i = -1;
    double worst = -dual_tol;
    bool changed = false;
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      for (int i = 0; i < nu; ++i) {
        if (s.bound[i] == Bound::free) continue;
        // Multiplier of the bound: +g at a lower bound, -g at an upper one.
        const double lambda =
            s.bound[i] == Bound::lower ? s.input_gradient(i) : -s.input_gradient(i);
        if (lambda >= -dual_tol) continue;
        if (first) {
          s.bound[i] = Bound::free;
          changed = true;
        } else if (lambda < worst) {
          worst = lambda;
          worst_k = k;
          worst_i = i;
        }
      }
    }
    if (worst_k >= 0) {
      stages_[worst_k].bound[worst_i] = Bound::free;
      changed = true;
    }
    return changed;
  }

  // Held road bounds after a full QP step: released when the multiplier turns negative, paid for
  // when it exceeds the penalty, else its augmented-Lagrangian estimate is updated. True when
  // the set changed or a held bound's multiplier has not settled yet.
  bool update_held_roads() {
    const int n = horizon();
    bool changed = false;
    const double rho = ms().road_penalty, w = road_stiffness();
    for (int k = 1; k <= n; ++k) {
      Stage& s = stages_[k];
      if (s.road != Road::at_upper && s.road != Road::at_lower) continue;
      const double py = s.x(iy) + s.dx(iy);
      const double outward =
          s.road == Road::at_upper ? py - ms().lateral_max : ms().lateral_min - py;
      const double eta = s.eta + w * outward;
      if (eta < 0) {
        s.road = Road::inside;
        s.eta = 0;
        changed = true;
      } else if (eta > rho) {
        s.road = s.road == Road::at_upper ? Road::above : Road::below;
        s.eta = rho;
        changed = true;
      } else {
        s.eta = eta;
        changed = changed || std::abs(outward) > road_tolerance;
      }
    }
    return changed;
  }

  // Road state of the stages whose bound is not held, from the QP's current point.
  void classify_free_roads() {
    const int n = horizon();
    for (int k = 1; k <= n; ++k) {
      Stage& s = stages_[k];
      if (s.road == Road::at_upper || s.road == Road::at_lower) continue;
      const double py = s.x(iy) + s.dx_qp(iy);
      s.road = py > ms().lateral_max + road_tolerance   ? Road::above
               : py < ms().lateral_min - road_tolerance ? Road::below
                                                        : Road::inside;
      s.eta = s.road == Road::inside ? 0.0 : ms().road_penalty;
    }
  }

  // Solves the QP of the current linearisation by a primal active-set method: from a feasible
  // point, each Riccati recursion gives the minimiser with the active input bounds fixed and the
  // held road bounds held; a step towards it stops where it meets an input bound (which is then
  // fixed) or a road bound (a kink of the exact penalty, which is then held); a full step frees
  // the input bounds and road bounds whose multipliers say so. The QP cost falls at every step,
  // so it cannot cycle. False when a reduced Hessian is not positive definite (the caller
  // regularises).
  bool solve_qp(double regularisation) {
    const int n = horizon();
    {
      Xv dx = Xv::Zero();
      for (int k = 0; k < n; ++k) {
        Stage& s = stages_[k];
        for (int i = 0; i < nu; ++i) {
          s.du_qp(i) = s.bound[i] == Bound::free ? 0.0 : bound_step(s, i);
        }
        s.dx_qp = dx;
        dx = s.a * dx + s.b * s.du_qp;
      }
      stages_[n].dx_qp = dx;
    }
    classify_free_roads();
    bool released = false;
    for (int q = 0; q < settings_.max_qp_iterations; ++q) {
      road_terms();
      ++recursions_;
      if (!riccati(regularisation)) return false;
      forward();
      // Longest step along (du - du_qp, dx - dx_qp) before a free input meets a bound or a free
      // road stage meets a road bound.
      double t = 1.0;
      int block_k = -1, block_i = -1;  // block_i = -1: a road bound
      for (int k = 0; k < n; ++k) {
        const Stage& s = stages_[k];
        for (int i = 0; i < nu; ++i) {
          if (s.bound[i] != Bound::free) continue;
          const double d = s.du(i) - s.du_qp(i), v = s.u(i) + s.du_qp(i);
          const double room = d < 0 ? ms().input_lower(i) - v : ms().input_upper(i) - v;
          if (d != 0 && room / d < t) {
            t = std::max(room / d, 0.0);
            block_k = k;
            block_i = i;
          }
        }
      }
      for (int k = 1; k <= n; ++k) {
        const Stage& s = stages_[k];
        if (s.road == Road::at_upper || s.road == Road::at_lower) continue;
        const double d = s.dx(iy) - s.dx_qp(iy), p = s.x(iy) + s.dx_qp(iy);
        double room = 0;
        if (s.road == Road::inside) {
          room = d > 0 ? ms().lateral_max - p : ms().lateral_min - p;
        } else if (s.road == Road::above && d < 0) {
          room = ms().lateral_max - p;
        } else if (s.road == Road::below && d > 0) {
          room = ms().lateral_min - p;
        } else {
          continue;
        }
        if (d != 0 && room / d < t) {
          t = std::max(room / d, 0.0);
          block_k = k;
          block_i = -1;
        }
      }
      if (block_k >= 0) {
        for (int k = 0; k <= n; ++k) {
          Stage& s = stages_[k];
          s.du_qp += t * (s.du - s.du_qp);
          s.dx_qp += t * (s.dx - s.dx_qp);
        }
        Stage& b = stages_[block_k];
        if (block_i >= 0) {
          const double mid = 0.5 * (ms().input_lower(block_i) + ms().input_upper(block_i));
          b.bound[block_i] = b.u(block_i) + b.du_qp(block_i) < mid ? Bound::lower : Bound::upper;
          b.du_qp(block_i) = bound_step(b, block_i);
        } else {
          const bool upper = b.x(iy) + b.dx_qp(iy) > 0.5 * (ms().lateral_min + ms().lateral_max);
          b.eta = b.road == Road::inside ? 0.0 : ms().road_penalty;
          b.road = upper ? Road::at_upper : Road::at_lower;
        }
        continue;
      }
      for (int k = 0; k <= n; ++k) {
        stages_[k].du_qp = stages_[k].du;
        stages_[k].dx_qp = stages_[k].dx;
      }
      const bool roads = update_held_roads();
      const bool inputs = release_inputs(!released);
      released = released || inputs;
      if (!roads && !inputs) return true;
    }
    // Cut short: the last step is still used; the forward pass projects it into the bounds.
    return true;
  }

  bool step_is_finite() const {
    for (const Stage& s : stages_) {
      if (!s.dx.allFinite() || !s.du.allFinite() || !s.gain.allFinite()) return false;
    }
    return true;
  }

  // Directional derivative of the exact-penalty cost along the QP step.
  double slope() const {
    const int n = horizon();
    const double rho = ms().road_penalty;
    double d = 0;
    for (int k = 0; k <= n; ++k) {
      const Stage& s = stages_[k];
      d += s.gx_cost.dot(s.dx);
      if (k < n) d += s.gu_cost.dot(s.du);
      if (k > 0 && k < n) d += s.gv_cost.dot(stages_[k - 1].du);
      if (k >= 1) {
        const double above = s.x(iy) - ms().lateral_max, below = ms().lateral_min - s.x(iy);
        const double dpy = s.dx(iy);
        if (above > 0) {
          d += rho * dpy;
        } else if (above == 0) {
          d += rho * std::max(dpy, 0.0);
        } else if (below > 0) {
          d -= rho * dpy;
        } else if (below == 0) {
          d += rho * std::max(-dpy, 0.0);
        }
      }
    }
    return d;
  }

  // One SQP step: QP by active set, then a line search along the nonlinear forward pass.
  bool sqp_step() {
    // Far from a solution the costates are poor and the exact Hessian strongly indefinite:
    // Gauss-Newton until the residual falls below exact_hessian_below.
    const bool want_exact =
        settings_.hessian == Settings::Hessian::exact && kkt_ < settings_.exact_hessian_below;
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
      const double alpha = line_search(slope());
      if (alpha > 0) {
        apply();
        if (exact_ && alpha == 1.0) regularisation_ *= 0.1;
        if (regularisation_ < 1e-9 * hessian_scale_) regularisation_ = 0.0;
        return true;
      }
      if (!exact_) {
        result_.status = Status::max_iterations;
        result_.message = "stalled: no decrease along the SQP step";
        return false;
      }
      regularisation_ = std::max(1e-6 * hessian_scale_, 10.0 * regularisation_);
    }
  }

  // Exact-penalty cost of the trial point.
  double trial_merit() const {
    const int n = horizon();
    const auto& set = ms();
    double value = 0;
    for (int k = 0; k <= n; ++k) {
      const Stage& s = stages_[k];
      const Uv* before = k == n ? nullptr : k == 0 ? &in_->u_prev : &stages_[k - 1].u_trial;
      detail::add_trial_stage_cost(value, set, *in_, s, before);
      if (k >= 1) value += set.road_penalty * problem_.road_violation(s.x_trial(iy));
    }
    return std::isfinite(value) ? value : std::numeric_limits<double>::infinity();
  }

  // Nonlinear forward pass (as in DDP): the inputs follow the step with the Riccati feedback on
  // the deviation of the simulated states, projected into their bounds.
  void trial_rollout(double alpha) {
    const int n = horizon();
    Zv dz = Zv::Zero();
    stages_[0].x_trial = in_->x0;
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      if (k > 0) {
        dz.template head<nx>() = s.x_trial - s.x;
        dz.template tail<nu>() = stages_[k - 1].u_trial - stages_[k - 1].u;
      }
      const Uv u = s.u + alpha * s.feedforward + s.gain * dz;
      s.u_trial = u.cwiseMax(ms().input_lower).cwiseMin(ms().input_upper);
      stages_[k + 1].x_trial = problem_.model().step(s.x_trial, s.u_trial, ms().dt);
    }
  }

  // Backtracking (Armijo, with an allowance for round-off once the predicted decrease is below
  // it); returns the accepted step length, or 0 with the iterate unchanged.
  double line_search(double slope) {
    const int n = horizon();
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.x_trial = s.x;
      if (k < n) s.u_trial = s.u;
    }
    const double phi0 = trial_merit();
    const double roundoff = 1e-12 * std::abs(phi0);
    double alpha = 1.0;
    for (int i = 0; i <= settings_.max_line_search; ++i, alpha *= 0.5) {
      trial_rollout(alpha);
      const double phi = trial_merit();
      if (phi <= phi0 + 1e-4 * alpha * std::min(slope, 0.0) + roundoff) return alpha;
    }
    return 0.0;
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
      }
    }
    stages_[n].x = r.x.col(n);
    kkt_ = r.kkt_residual;
    result_.status = r.status == Status::converged ? Status::converged : Status::max_iterations;
    result_.message = "an active-set step failed (" + result_.message +
                      "); this is the interior point's solution";
  }

  void fail(std::string why) {
    result_.status = Status::failed;
    result_.message = std::move(why);
  }

  MpcProblem<M> problem_;
  Settings settings_;
  StructuredSolver<M> cold_solver_;  // the interior-point cold start
  int cold_iterations_ = 0;          // the interior point's, in this solve
  bool warm_started_ = false;
  bool seeded_ = false;  // this solve started from the interior point's solution
  std::vector<Stage> stages_;
  SolveResult<M> result_;
  const MpcInstance<M>* in_ = nullptr;
  double kkt_ = NAN;
  double kkt_scale_ = 1.0;
  double hessian_scale_ = 1.0;
  double regularisation_ = 0.0;
  int recursions_ = 0;
  bool exact_ = false;
  bool has_solution_ = false;
};

}  // namespace hlmpc
