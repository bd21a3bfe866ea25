/// @file
/// The primal-dual interior-point step of the structured solver, as algebra on its stages: the
/// barrier-modified QP data, the primal and dual recovery after the Riccati recursion, the
/// fraction-to-boundary step limits, the complementarity and the update of the iterate.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/solvers/detail/riccati.hpp"

namespace hlmpc::detail {

// A stage of the structured solver: its primal and dual iterate, cost terms, step and trial
// point.
template <VehicleModel M>
struct InteriorPointStage : RiccatiStage<M> {
  using Xv = Eigen::Matrix<double, M::nx, 1>;
  using Uv = Eigen::Matrix<double, M::nu, 1>;
  using Soft = Eigen::Matrix<double, 4, 1>;  // e1 = s_hi - (p_y - max), e2 = s_hi,
                                             // e3 = s_lo - (min - p_y), e4 = s_lo

  // Primal iterate: x_k (k = 0..N), u_k (k < N), road slacks (k >= 1).
  Xv x = Xv::Zero();
  Uv u = Uv::Zero();
  double s_hi = 0, s_lo = 0;
  // Dual iterate of the inequalities, and their distances to the bounds.
  Uv lam_lo = Uv::Zero(), lam_hi = Uv::Zero();
  Soft eta = Soft::Zero();
  Uv d_lo = Uv::Ones(), d_hi = Uv::Ones();
  Soft e = Soft::Ones();
  // Input-rate bounds: distances r_lo = (u_k - u_{k-1}) - dt rate_lower, r_hi = dt rate_upper -
  // (u_k - u_{k-1}) (+infinity for an unbounded side, whose dual stays 0), duals and step.
  Uv r_lo = Uv::Ones(), r_hi = Uv::Ones();
  Uv mu_lo = Uv::Zero(), mu_hi = Uv::Zero();
  Uv dr_lo = Uv::Zero(), dr_hi = Uv::Zero(), dmu_lo = Uv::Zero(), dmu_hi = Uv::Zero();
  Uv aff_dr_lo = Uv::Zero(), aff_dr_hi = Uv::Zero(), aff_dmu_lo = Uv::Zero(),
     aff_dmu_hi = Uv::Zero();
  // Cost gradient (cost only, for the merit slope) and diagonal state Hessian; the QP's, with
  // the barrier terms and the eliminated soft terms, are qx, qu, qv and hx, huu (base).
  Xv gx_cost = Xv::Zero();
  Uv gv_cost = Uv::Zero(), gu_cost = Uv::Zero();
  Xv hxx = Xv::Zero();
  double gs_hi = 0, gs_lo = 0;  // slack gradients for the slack recovery
  // Step.
  Xv dx = Xv::Zero();
  Uv du = Uv::Zero();
  double ds_hi = 0, ds_lo = 0;
  Uv dlam_lo = Uv::Zero(), dlam_hi = Uv::Zero();
  Soft deta = Soft::Zero();
  Uv dd_lo = Uv::Zero(), dd_hi = Uv::Zero();
  Soft de = Soft::Zero();
  // Predictor step kept for the corrector.
  Uv aff_dlam_lo = Uv::Zero(), aff_dlam_hi = Uv::Zero(), aff_dd_lo = Uv::Zero(),
     aff_dd_hi = Uv::Zero();
  Soft aff_deta = Soft::Zero(), aff_de = Soft::Zero();
  // Diagonal of the tracking weight at this stage, for the current instance.
  Xv tracking_weight = Xv::Zero();
  // Trial point of the line search.
  Xv x_trial = Xv::Zero();
  Uv u_trial = Uv::Zero();
  double s_hi_trial = 0, s_lo_trial = 0;
};

// The road bounds' four distances of a stage at lateral position py with slacks s_hi, s_lo.
template <VehicleModel M>
void soft_distances(const MpcSettings<M>& mpc, double py, double s_hi, double s_lo,
                    typename InteriorPointStage<M>::Soft& e) {
  e(0) = s_hi - (py - mpc.lateral_max);
  e(1) = s_hi;
  e(2) = s_lo - (mpc.lateral_min - py);
  e(3) = s_lo;
}

/// The interior point's step algebra on the structured solver's stages, which the solver hands
/// it with the settings: a view, made for each use; the solver runs the iterations around it
/// (start, linearisation, predictor-corrector, line search, result).
template <VehicleModel M>
class InteriorPointStep {
 public:
  using Stage = InteriorPointStage<M>;  ///< the stages it works on
  using Soft = typename Stage::Soft;    ///< the road bounds' four distances

  using Input = typename Stage::Uv;  ///< an input

  /// `u_prev` is the input before stage 0, which the first rate bound is against.
  InteriorPointStep(const MpcSettings<M>& mpc, const Input& u_prev, std::vector<Stage>& stages)
      : mpc_(mpc), stages_(stages), rates_(mpc.has_input_rate_bounds()), u_prev_(u_prev) {}

  /// The rate distances of input u after `before` (+infinity on an unbounded side).
  static void rate_distances(const MpcSettings<M>& mpc, const Input& u, const Input& before,
                             Input& r_lo, Input& r_hi) {
    const Input w = u - before;
    r_lo = w - mpc.dt * mpc.input_rate_lower;
    r_hi = mpc.dt * mpc.input_rate_upper - w;
  }

  /// Input u, moved no further from `before` than half the (bounded) rate bounds allow.
  static Input half_rate_towards(const MpcSettings<M>& mpc, const Input& u, const Input& before) {
    Input out = u;
    for (int i = 0; i < nu; ++i) {
      if (std::isfinite(mpc.input_rate_lower(i))) {
        out(i) = std::max(out(i), before(i) + 0.5 * mpc.dt * mpc.input_rate_lower(i));
      }
      if (std::isfinite(mpc.input_rate_upper(i))) {
        out(i) = std::min(out(i), before(i) + 0.5 * mpc.dt * mpc.input_rate_upper(i));
      }
    }
    return out;
  }

  /// Input u moved strictly inside the rate bounds after `before` (by the input bounds' margin, or
  /// 1e-4 of the rate range per stage if that is smaller), and kept inside the input bounds'.
  static Input strictly_reachable(const MpcSettings<M>& mpc, const Input& u, const Input& before,
                                  const Input& margin) {
    Input out = u;
    for (int i = 0; i < nu; ++i) {
      const double lo_rate = before(i) + mpc.dt * mpc.input_rate_lower(i);
      const double hi_rate = before(i) + mpc.dt * mpc.input_rate_upper(i);
      const double room = std::isfinite(hi_rate - lo_rate) ? 1e-4 * (hi_rate - lo_rate) : margin(i);
      const double lo =
          std::max(mpc.input_lower(i) + margin(i), lo_rate + std::min(room, margin(i)));
      const double hi =
          std::min(mpc.input_upper(i) - margin(i), hi_rate - std::min(room, margin(i)));
      // Empty only for a u_prev outside the input bounds that one stage barely reaches back.
      out(i) = lo <= hi ? std::clamp(u(i), lo, hi) : 0.5 * (lo + hi);
    }
    return out;
  }

  // Builds the barrier-modified gradient for complementarity targets tau (predictor: tau = 0):
  // tau_u(k, side) for the input bounds (side 0, 1) and the rate bounds (2, 3).
  // Hessians (with sigma = lambda / d) are built when `with_hessian`.
  template <class TauU, class TauS>
  void assemble(const TauU& tau_u, const TauS& tau_s, bool with_hessian) {
    const int n = horizon();
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.qx = s.gx_cost;
      s.qv = s.gv_cost;
      if (with_hessian) s.hx = s.hxx;
      if (k < n) {
        const Uv tl = tau_u(k, 0), th = tau_u(k, 1);
        s.qu = s.gu_cost - tl.cwiseQuotient(s.d_lo) + th.cwiseQuotient(s.d_hi);
        if (with_hessian) {
          s.huu += s.lam_lo.cwiseQuotient(s.d_lo) + s.lam_hi.cwiseQuotient(s.d_hi);
        }
        if (rates_) {
          // The barrier of u_k - u_{k-1}: the rate term's structure in (u_k, u_{k-1}).
          const Uv g = -tau_u(k, 2).cwiseQuotient(s.r_lo) + tau_u(k, 3).cwiseQuotient(s.r_hi);
          s.qu += g;
          if (k > 0) s.qv -= g;
          if (with_hessian) {
            const Uv sig = s.mu_lo.cwiseQuotient(s.r_lo) + s.mu_hi.cwiseQuotient(s.r_hi);
            s.huu += sig;
            if (k > 0) s.hvv += sig;
          }
        }
      }
      if (k >= 1) {
        const Soft tau = tau_s(k);
        const Soft sig = s.eta.cwiseQuotient(s.e);
        const double rho = ms().road_penalty;
        s.gs_hi = rho - tau(0) / s.e(0) - tau(1) / s.e(1);
        s.gs_lo = rho - tau(2) / s.e(2) - tau(3) / s.e(3);
        const double hi_sum = sig(0) + sig(1), lo_sum = sig(2) + sig(3);
        s.qx(iy) += tau(0) / s.e(0) + sig(0) * s.gs_hi / hi_sum - tau(2) / s.e(2) -
                    sig(2) * s.gs_lo / lo_sum;
        if (with_hessian) {
          s.hx(iy) += sig(0) * sig(1) / hi_sum + sig(2) * sig(3) / lo_sum;
        }
      }
    }
  }

  // Forward pass: primal step, slack and dual recovery, for complementarity targets tau.
  template <class TauU, class TauS>
  void forward(const TauU& tau_u, const TauS& tau_s) {
    const int n = horizon();
    Zv dz = Zv::Zero();
    for (int k = 0; k < n; ++k) {
      Stage& s = stages_[k];
      s.dx = dz.template head<nx>();
      s.du = s.gain * dz + s.feedforward;
      s.dd_lo = s.du;
      s.dd_hi = -s.du;
      const Uv tl = tau_u(k, 0), th = tau_u(k, 1);
      s.dlam_lo = tl.cwiseQuotient(s.d_lo) - s.lam_lo -
                  s.lam_lo.cwiseQuotient(s.d_lo).cwiseProduct(s.dd_lo);
      s.dlam_hi = th.cwiseQuotient(s.d_hi) - s.lam_hi -
                  s.lam_hi.cwiseQuotient(s.d_hi).cwiseProduct(s.dd_hi);
      if (rates_) {
        s.dr_lo = s.du - dz.template tail<nu>();
        s.dr_hi = -s.dr_lo;
        s.dmu_lo = tau_u(k, 2).cwiseQuotient(s.r_lo) - s.mu_lo -
                   s.mu_lo.cwiseQuotient(s.r_lo).cwiseProduct(s.dr_lo);
        s.dmu_hi = tau_u(k, 3).cwiseQuotient(s.r_hi) - s.mu_hi -
                   s.mu_hi.cwiseQuotient(s.r_hi).cwiseProduct(s.dr_hi);
      }
      Zv next;
      next.template head<nx>() = s.a * s.dx + s.b * s.du + s.c;
      next.template tail<nu>() = s.du;
      dz = next;
    }
    stages_[n].dx = dz.template head<nx>();
    for (int k = 1; k <= n; ++k) {
      Stage& s = stages_[k];
      const Soft tau = tau_s(k);
      const Soft sig = s.eta.cwiseQuotient(s.e);
      const double dpy = s.dx(iy);
      s.ds_hi = (-s.gs_hi + sig(0) * dpy) / (sig(0) + sig(1));
      s.ds_lo = (-s.gs_lo - sig(2) * dpy) / (sig(2) + sig(3));
      s.de(0) = s.ds_hi - dpy;
      s.de(1) = s.ds_hi;
      s.de(2) = s.ds_lo + dpy;
      s.de(3) = s.ds_lo;
      s.deta = tau.cwiseQuotient(s.e) - s.eta - sig.cwiseProduct(s.de);
    }
  }

  // Largest step in (0, 1] keeping v + alpha dv >= (1 - fraction) v.
  template <class V, class D>
  static double max_step(const V& v, const D& dv, double fraction, double alpha) {
    for (int i = 0; i < v.size(); ++i) {
      if (dv(i) < 0) alpha = std::min(alpha, -fraction * v(i) / dv(i));
    }
    return alpha;
  }

  void step_limits(double fraction, double& alpha_primal, double& alpha_dual) const {
    alpha_primal = 1.0;
    alpha_dual = 1.0;
    const int n = horizon();
    for (int k = 0; k <= n; ++k) {
      const Stage& s = stages_[k];
      if (k < n) {
        alpha_primal = max_step(s.d_lo, s.dd_lo, fraction, alpha_primal);
        alpha_primal = max_step(s.d_hi, s.dd_hi, fraction, alpha_primal);
        alpha_dual = max_step(s.lam_lo, s.dlam_lo, fraction, alpha_dual);
        alpha_dual = max_step(s.lam_hi, s.dlam_hi, fraction, alpha_dual);
        if (rates_) {
          alpha_primal = max_step(s.r_lo, s.dr_lo, fraction, alpha_primal);
          alpha_primal = max_step(s.r_hi, s.dr_hi, fraction, alpha_primal);
          alpha_dual = max_step(s.mu_lo, s.dmu_lo, fraction, alpha_dual);
          alpha_dual = max_step(s.mu_hi, s.dmu_hi, fraction, alpha_dual);
        }
      }
      if (k >= 1) {
        alpha_primal = max_step(s.e, s.de, fraction, alpha_primal);
        alpha_dual = max_step(s.eta, s.deta, fraction, alpha_dual);
      }
    }
  }

  // Mean complementarity after a step of the given lengths (0, 0: at the current iterate; the
  // step arrays are then not read, so stale values cannot leak in).
  double mean_complementarity(double alpha_primal, double alpha_dual) const {
    const int n = horizon();
    if (alpha_primal == 0.0 && alpha_dual == 0.0) {
      double sum = 0;
      int m = 0;
      for (int k = 0; k <= n; ++k) {
        const Stage& s = stages_[k];
        if (k < n) {
          sum += s.d_lo.dot(s.lam_lo) + s.d_hi.dot(s.lam_hi);
          m += 2 * nu;
          if (rates_) add_rate_complementarity(s, 0, 0, sum, m);
        }
        if (k >= 1) {
          sum += s.e.dot(s.eta);
          m += 4;
        }
      }
      return sum / m;
    }
    double sum = 0;
    int m = 0;
    for (int k = 0; k <= n; ++k) {
      const Stage& s = stages_[k];
      if (k < n) {
        sum += (s.d_lo + alpha_primal * s.dd_lo).dot(s.lam_lo + alpha_dual * s.dlam_lo);
        sum += (s.d_hi + alpha_primal * s.dd_hi).dot(s.lam_hi + alpha_dual * s.dlam_hi);
        m += 2 * nu;
        if (rates_) add_rate_complementarity(s, alpha_primal, alpha_dual, sum, m);
      }
      if (k >= 1) {
        sum += (s.e + alpha_primal * s.de).dot(s.eta + alpha_dual * s.deta);
        m += 4;
      }
    }
    return sum / m;
  }

  bool step_is_finite() const {
    for (const Stage& s : stages_) {
      if (!s.dx.allFinite() || !s.du.allFinite() || !s.deta.allFinite() ||
          !std::isfinite(s.ds_hi) || !std::isfinite(s.ds_lo) || !s.dlam_lo.allFinite() ||
          !s.dlam_hi.allFinite() || !s.dmu_lo.allFinite() || !s.dmu_hi.allFinite()) {
        return false;
      }
    }
    return true;
  }

  void apply(double alpha_dual) {
    const int n = horizon();
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.x = s.x_trial;
      if (k < n) {
        s.u = s.u_trial;
        s.d_lo = s.u - ms().input_lower;
        s.d_hi = ms().input_upper - s.u;
        s.lam_lo += alpha_dual * s.dlam_lo;
        s.lam_hi += alpha_dual * s.dlam_hi;
        if (rates_) {
          rate_distances(ms(), s.u, k == 0 ? u_prev_ : Uv(stages_[k - 1].u), s.r_lo, s.r_hi);
          s.mu_lo += alpha_dual * s.dmu_lo;
          s.mu_hi += alpha_dual * s.dmu_hi;
        }
      }
      if (k >= 1) {
        s.s_hi = s.s_hi_trial;
        s.s_lo = s.s_lo_trial;
        soft_distances(ms(), s.x(iy), s.s_hi, s.s_lo, s.e);
        s.eta += alpha_dual * s.deta;
      }
    }
  }

 private:
  static constexpr int nx = M::nx;
  static constexpr int nu = M::nu;
  static constexpr int na = nx + nu;  // augmented state [x_k; u_{k-1}]
  static constexpr int iy = M::lateral_position_index;
  using Xv = typename Stage::Xv;
  using Uv = typename Stage::Uv;
  using Zv = Eigen::Matrix<double, na, 1>;

  const MpcSettings<M>& ms() const { return mpc_; }
  int horizon() const { return mpc_.horizon; }

  // Adds the complementarity products of the bounded rate sides after a step of the given lengths
  // (at the current iterate for 0, 0) to `sum`, and their count to `m`.
  void add_rate_complementarity(const Stage& s, double alpha_primal, double alpha_dual, double& sum,
                                int& m) const {
    const bool here = alpha_primal == 0.0 && alpha_dual == 0.0;
    for (int i = 0; i < nu; ++i) {
      if (std::isfinite(ms().input_rate_lower(i))) {
        sum += here ? s.r_lo(i) * s.mu_lo(i)
                    : (s.r_lo(i) + alpha_primal * s.dr_lo(i)) *
                          (s.mu_lo(i) + alpha_dual * s.dmu_lo(i));
        ++m;
      }
      if (std::isfinite(ms().input_rate_upper(i))) {
        sum += here ? s.r_hi(i) * s.mu_hi(i)
                    : (s.r_hi(i) + alpha_primal * s.dr_hi(i)) *
                          (s.mu_hi(i) + alpha_dual * s.dmu_hi(i));
        ++m;
      }
    }
  }

  const MpcSettings<M>& mpc_;
  std::vector<Stage>& stages_;
  bool rates_;  // some input rate is bounded
  Uv u_prev_;   // the input before stage 0
};

}  // namespace hlmpc::detail
