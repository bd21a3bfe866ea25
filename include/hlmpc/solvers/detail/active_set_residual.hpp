/// @file
/// The active-set solver's convergence test: the first-order residual of an iterate (a rollout
/// with its active set), from one adjoint recursion that also leaves the costates for the exact
/// Hessian.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/solvers/detail/active_set_qp.hpp"
#include "hlmpc/solvers/detail/active_set_stage.hpp"

namespace hlmpc::detail {

// Signed road multiplier of a stage at the iterate: rho where a bound is crossed, the QP's
// estimate where the iterate sits on a bound the QP holds, zero inside.
template <VehicleModel M>
double road_multiplier(const MpcSettings<M>& mpc, const ActiveSetStage<M>& s) {
  constexpr int iy = M::lateral_position_index;
  constexpr double band = 1e-8;  // [m]
  const double rho = mpc.road_penalty;
  const double above = s.x(iy) - mpc.lateral_max, below = mpc.lateral_min - s.x(iy);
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

// The residual, scaled as the structured solver's (docs/mpc.md), and the scale: the multipliers'
// typical size, which the dual tolerance is relative to.
struct ActiveSetResidual {
  double residual;
  double scale;
};

// The projected input gradient of the reduced problem at the stages' iterate; writes each stage's
// costate.
template <VehicleModel M>
ActiveSetResidual active_set_residual(const MpcSettings<M>& mpc, const Input<M>& u_prev,
                                      std::vector<ActiveSetStage<M>>& stages) {
  using Xv = typename ActiveSetStage<M>::Xv;
  using Uv = typename ActiveSetStage<M>::Uv;
  constexpr int nx = M::nx, nu = M::nu, iy = M::lateral_position_index;
  const int n = static_cast<int>(stages.size()) - 1;
  double stationarity = 0, multipliers = 0;
  int count = 0;
  Xv lam_x = stages[n].gx_cost;
  lam_x(iy) += road_multiplier(mpc, stages[n]);
  Uv lam_v = Uv::Zero();
  const bool rates = mpc.has_input_rate_bounds();
  for (int k = n - 1; k >= 0; --k) {
    ActiveSetStage<M>& s = stages[k];
    s.costate = lam_x;
    Uv g = s.gu_cost + s.b.transpose() * lam_x + lam_v;
    if (rates) {
      // The rate bound of stage k acts on u_k (+) and that of stage k + 1 on u_k (-).
      for (int i = 0; i < nu; ++i) {
        const double own = ActiveSetQp<M>::rate_multiplier(mpc, u_prev, stages, k, i);
        const double next =
            k + 1 < n ? ActiveSetQp<M>::rate_multiplier(mpc, u_prev, stages, k + 1, i) : 0.0;
        g(i) += own - next;
        multipliers += std::abs(own);
      }
    }
    for (int i = 0; i < nu; ++i) {
      // A ramp at a rate bound ends on an input bound only to round-off.
      const double on_bound = rates ? 1e-10 * (mpc.input_upper(i) - mpc.input_lower(i)) : 0.0;
      if (s.u(i) <= mpc.input_lower(i) + on_bound) {
        stationarity = std::max(stationarity, -g(i));
        multipliers += std::abs(g(i));
      } else if (s.u(i) >= mpc.input_upper(i) - on_bound) {
        stationarity = std::max(stationarity, g(i));
        multipliers += std::abs(g(i));
      } else {
        stationarity = std::max(stationarity, std::abs(g(i)));
      }
    }
    multipliers += lam_x.cwiseAbs().sum() + std::abs(road_multiplier(mpc, stages[k + 1]));
    count += 2 * nu + nx + 4;
    if (k > 0) {
      Xv gx = s.gx_cost;
      gx(iy) += road_multiplier(mpc, s);
      lam_x = gx + s.a.transpose() * lam_x;
      lam_v = s.gv_cost;
    }
  }
  const double scale = std::max(100.0, multipliers / std::max(count, 1)) / 100.0;
  return {stationarity / scale, scale};
}

}  // namespace hlmpc::detail
