/// @file
/// The Riccati recursion both Riccati-based solvers take their steps from: the stage-wise QP in
/// the augmented state z_k = [x_k; u_{k-1}] (so the input-rate term is a stage cost), with some
/// inputs fixed (the active-set solver's active bounds) and, for lifted iterates, defects.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/symmetrise.hpp"

namespace hlmpc::detail {

/// What the recursion reads and writes at one stage. A solver's stage derives from it and fills
/// the linearisation and the QP data before each recursion.
template <VehicleModel M>
struct RiccatiStage {
  static constexpr int nx = M::nx;
  static constexpr int nu = M::nu;
  static constexpr int na = nx + nu;
  using Xv = Eigen::Matrix<double, nx, 1>;
  using Uv = Eigen::Matrix<double, nu, 1>;
  using Zv = Eigen::Matrix<double, na, 1>;
  using Um = Eigen::Matrix<double, nu, nu>;
  using Uz = Eigen::Matrix<double, nu, na>;
  using Pm = Eigen::Matrix<double, na, na>;

  // Linearisation x_{k+1} ~ f(x_k, u_k) + A dx + B du, and its defect c = f(x_k, u_k) - x_{k+1}.
  StateJacobian<M> a = StateJacobian<M>::Zero();
  InputJacobian<M> b = InputJacobian<M>::Zero();
  Xv c = Xv::Zero();
  // QP data: gradients and Hessian diagonals in x_k, u_{k-1} (the rate term) and u_k.
  Xv qx = Xv::Zero(), hx = Xv::Zero();
  Uv qv = Uv::Zero(), hvv = Uv::Zero();
  Uv qu = Uv::Zero(), huu = Uv::Zero();
  // Exact Hessian: the dynamics' curvature weighted by the costate of x_{k+1}.
  Xv costate = Xv::Zero();
  Eigen::Matrix<double, nx, nx> curv_xx = Eigen::Matrix<double, nx, nx>::Zero();
  Eigen::Matrix<double, nu, nx> curv_ux = Eigen::Matrix<double, nu, nx>::Zero();
  Um curv_uu = Um::Zero();
  // Factorisation: Q_uu (before the fixed inputs are eliminated), Q_uz, the inverse of the
  // reduced Q_uu, the value function (P, p) and the policy du_k = K_k dz_k + k_k; the input
  // gradient of the stage's QP with the value function (its multipliers' sign test).
  Um quu = Um::Zero();
  Uz quz = Uz::Zero();
  Um quu_inv = Um::Zero();
  Pm p_mat = Pm::Zero();
  Zv p_vec = Zv::Zero();
  Uz gain = Uz::Zero();
  Uv feedforward = Uv::Zero();
  Uv qu_total = Uv::Zero();
};

/// No input fixed (the interior point keeps its bounds by barriers). A fixed input's row is
/// du_i = step, or, where it `follows_previous`, du_i = du_{k-1},i + step (an input-rate bound held
/// exactly: feedback on the previous input, which z_k carries).
struct NoFixedInputs {
  constexpr bool operator()(int, int) const { return false; }
  constexpr double step(int, int) const { return 0.0; }
  constexpr bool follows_previous(int, int) const { return false; }
};

/// Whether Eigen's LLT of the symmetric `m` (its lower triangle) succeeds: for one or two inputs,
/// its pivots computed as it computes them (so with the same answer, also for NaN), without the
/// factor and the norm it keeps.
template <int nu>
bool cholesky_succeeds(const Eigen::Matrix<double, nu, nu>& m) {
  if constexpr (nu == 1) {
    return !(m(0, 0) <= 0.0);
  } else if constexpr (nu == 2) {
    if (m(0, 0) <= 0.0) return false;
    const double l10 = m(1, 0) / std::sqrt(m(0, 0));
    return !(m(1, 1) - l10 * l10 <= 0.0);
  } else {
    return Eigen::LLT<Eigen::Matrix<double, nu, nu>>(m).info() == Eigen::Success;
  }
}

/// The backward recursion over `stages` (0..N). With `factor`, Q_uu is formed, the fixed inputs
/// eliminated (their rows become du_i = fixed.step(k, i), with zero feedback, or with feedback on
/// du_{k-1},i where they follow the previous input) and the value
/// function's Hessian propagated; without, only the gradients are (a second right-hand side on
/// the same factorisation, as for a predictor-corrector). `exact` adds the dynamics' curvature;
/// `regularisation` is added to the input and state Hessians. `with_defects` propagates the
/// defects c (lifted iterates; a rollout has none). `from` is the last stage to recompute: the
/// stages after it keep what the previous recursion left in them, which is what they would get
/// again where their data has not changed since (-1 or the horizon: every stage). Returns false
/// when a reduced Q_uu is not positive definite.
template <bool with_defects, class Stages, class Fixed>
bool riccati(Stages& stages, bool factor, bool exact, double regularisation, const Fixed& fixed,
             int from = -1) {
  using Stage = typename Stages::value_type;
  constexpr int nx = Stage::nx, nu = Stage::nu;
  using Zv = typename Stage::Zv;
  using Uv = typename Stage::Uv;
  using Um = typename Stage::Um;
  using Uz = typename Stage::Uz;
  const int n = static_cast<int>(stages.size()) - 1;
  if (from < 0 || from > n) from = n;
  if (from == n) {
    Stage& t = stages[n];
    if (factor) {
      t.p_mat.setZero();
      t.p_mat.template topLeftCorner<nx, nx>().diagonal() = t.hx;
    }
    t.p_vec.setZero();
    t.p_vec.template head<nx>() = t.qx;
  }
  for (int k = std::min(from, n - 1); k >= 0; --k) {
    Stage& s = stages[k];
    const Stage& t = stages[k + 1];
    const auto pxx = t.p_mat.template topLeftCorner<nx, nx>();
    Zv y = t.p_vec;  // the value function's gradient at the linearised next state
    if constexpr (with_defects) y.noalias() += t.p_mat.template leftCols<nx>() * s.c;
    if (factor) {
      const auto pvx = t.p_mat.template bottomLeftCorner<nu, nx>();
      const auto pvv = t.p_mat.template bottomRightCorner<nu, nu>();
      // G' P' G with G = [B; I]: B' Pxx B + Pvx B + (Pvx B)' + Pvv.
      const Eigen::Matrix<double, nu, nx> bp = s.b.transpose() * pxx + pvx;
      const Um pvx_b = pvx * s.b;
      s.quu = bp * s.b + pvx_b.transpose() + pvv;
      s.quu.diagonal() += s.huu;
      s.quz.template leftCols<nx>() = bp * s.a;
      s.quz.template rightCols<nu>().setZero();
      s.quz.template rightCols<nu>().diagonal() = -s.hvv;
      if (exact) {
        s.quu += s.curv_uu;
        s.quz.template leftCols<nx>() += s.curv_ux;
      }
      s.quu.diagonal().array() += regularisation;
      Um reduced = s.quu;
      Uz rz = s.quz;
      bool follows = false;
      for (int i = 0; i < nu; ++i) {
        if (!fixed(k, i)) continue;
        reduced.row(i).setZero();
        reduced.col(i).setZero();
        reduced(i, i) = 1.0;
        rz.row(i).setZero();
        follows = follows || fixed.follows_previous(k, i);
      }
      if (follows) {
        // A following row's feedback moves to the free rows' right-hand side, as its step does.
        for (int i = 0; i < nu; ++i) {
          if (fixed(k, i) && fixed.follows_previous(k, i)) rz.col(nx + i) += s.quu.col(i);
        }
        for (int i = 0; i < nu; ++i) {
          if (!fixed(k, i)) continue;
          rz.row(i).setZero();
          if (fixed.follows_previous(k, i)) rz(i, nx + i) = -1.0;
        }
      }
      if (!cholesky_succeeds<nu>(reduced)) return false;
      // The fixed-size inverse is closed-form for small nu, far cheaper than triangular solves.
      s.quu_inv = reduced.inverse();
      s.gain.noalias() = -s.quu_inv * rz;
      if (k > 0) {
        // Value function of the closed loop under the policy. In the free rows the policy is
        // stationary, so of the cross terms K' (Quu K + Quz) only the fixed rows' remain: none
        // where they have no feedback, as without fixed inputs.
        auto& p = s.p_mat;
        p.setZero();
        p.template topLeftCorner<nx, nx>() = s.a.transpose() * pxx * s.a;
        p.template topLeftCorner<nx, nx>().diagonal() += s.hx;
        if (exact) p.template topLeftCorner<nx, nx>() += s.curv_xx;
        p.template topLeftCorner<nx, nx>().diagonal().array() += regularisation;
        p.template bottomRightCorner<nu, nu>().diagonal() = s.hvv;
        p.noalias() += s.quz.transpose() * s.gain;
        if (follows) {
          const Uz stationarity = s.quu * s.gain + s.quz;
          for (int i = 0; i < nu; ++i) {
            if (fixed(k, i) && fixed.follows_previous(k, i)) p.row(nx + i) += stationarity.row(i);
          }
        }
        symmetrise(p);  // symmetric to round-off
      }
    }
    s.qu_total = s.qu + s.b.transpose() * y.template head<nx>() + y.template tail<nu>();
    // The fixed inputs' columns move to the right-hand side; their rows are du_i = step.
    Uv rq = s.qu_total;
    for (int i = 0; i < nu; ++i) {
      if (fixed(k, i)) rq += s.quu.col(i) * fixed.step(k, i);
    }
    for (int i = 0; i < nu; ++i) {
      if (fixed(k, i)) rq(i) = -fixed.step(k, i);
    }
    s.feedforward.noalias() = -s.quu_inv * rq;
    if (k > 0) {
      s.p_vec.template head<nx>() = s.qx + s.a.transpose() * y.template head<nx>();
      s.p_vec.template tail<nu>() = s.qv;
      s.p_vec.noalias() += s.quz.transpose() * s.feedforward;
      for (int i = 0; i < nu; ++i) {
        if (!fixed(k, i) || !fixed.follows_previous(k, i)) continue;
        s.p_vec(nx + i) += s.quu.row(i).dot(s.feedforward) + s.qu_total(i);
      }
    }
  }
  return true;
}

}  // namespace hlmpc::detail
