/// @file
/// The structured solver's globalisation: a backtracking search on the barrier objective along
/// the nonlinear forward pass, which keeps inputs, slacks and rates inside the
/// fraction-to-boundary region of their bounds.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/solvers/detail/interior_point_step.hpp"
#include "hlmpc/solvers/detail/line_search.hpp"
#include "hlmpc/solvers/detail/stage_terms.hpp"

namespace hlmpc::detail {

/// The line search on the structured solver's stages, which the solver hands it with the problem
/// and the instance: a view, made for each search.
template <VehicleModel M>
class InteriorPointLineSearch {
 public:
  using Stage = InteriorPointStage<M>;  ///< the stages it works on

  /// A search for `problem`'s instance `in` on `stages`, of at most `max_halvings` + 1 trials.
  InteriorPointLineSearch(const MpcProblem<M>& problem, const MpcInstance<M>& in,
                          std::vector<Stage>& stages, int max_halvings)
      : problem_(problem), in_(in), stages_(stages), max_halvings_(max_halvings) {}

  /// Backtracking on the barrier objective for barrier parameter `mu` along the nonlinear forward
  /// pass (Armijo, with an allowance for round-off once the predicted decrease is below it);
  /// returns the primal step length, 0 (and the trial point reset to the iterate) when no trial
  /// decreases the objective.
  double search(double mu, double fraction) {
    const int n = horizon();
    double slope = 0, phi0 = 0;
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.x_trial = s.x;
      s.s_hi_trial = s.s_hi;
      s.s_lo_trial = s.s_lo;
      if (k < n) s.u_trial = s.u;
      slope += s.gx_cost.dot(s.dx);
      if (k < n) {
        slope +=
            s.gu_cost.dot(s.du) + s.gv_cost.dot(k == 0 ? Uv::Zero().eval() : stages_[k - 1].du);
        slope -= mu * (s.dd_lo.cwiseQuotient(s.d_lo).sum() + s.dd_hi.cwiseQuotient(s.d_hi).sum());
        if (rates()) {
          slope -= mu * (s.dr_lo.cwiseQuotient(s.r_lo).sum() + s.dr_hi.cwiseQuotient(s.r_hi).sum());
        }
      }
      if (k >= 1) {
        slope += ms().road_penalty * (s.ds_hi + s.ds_lo) - mu * s.de.cwiseQuotient(s.e).sum();
      }
    }
    phi0 = trial_objective(mu);
    // The rate bounds chain the inputs, so a projection of each input into its window after the
    // trial's input before distorts the step: the search starts at the rate bounds' own
    // fraction-to-boundary step instead.
    const double longest = rates() ? rate_step_limit(fraction) : 1.0;
    const double alpha =
        longest * backtracking(phi0, longest * slope, max_halvings_, [&](double a) {
          trial_rollout(longest * a, fraction);
          return trial_objective(mu);
        });
    if (alpha > 0) return alpha;
    for (Stage& s : stages_) {
      s.x_trial = s.x;
      s.u_trial = s.u;
      s.s_hi_trial = s.s_hi;
      s.s_lo_trial = s.s_lo;
    }
    return 0.0;
  }

 private:
  static constexpr int nu = M::nu;
  static constexpr int iy = M::lateral_position_index;
  using Uv = typename Stage::Uv;
  using Soft = typename Stage::Soft;

  const MpcSettings<M>& ms() const { return problem_.settings(); }
  int horizon() const { return problem_.horizon(); }
  bool rates() const { return ms().has_input_rate_bounds(); }

  // Barrier objective (cost + rho * slacks - mu * sum log distances) of the trial point.
  double trial_objective(double mu) const {
    const int n = horizon();
    const auto& set = ms();
    double value = 0;
    for (int k = 0; k <= n; ++k) {
      const Stage& s = stages_[k];
      const Uv* before = k == n ? nullptr : k == 0 ? &in_.u_prev : &stages_[k - 1].u_trial;
      add_trial_stage_cost(value, set, in_, k, s, before);
      if (k < n) {
        // One logarithm of the product of the distances (each in (0, range]) instead of 2 nu.
        const double product =
            ((s.u_trial - set.input_lower).array() * (set.input_upper - s.u_trial).array()).prod();
        value -= mu * std::log(product);
        if (rates() && !add_rate_barrier(value, mu, s.u_trial,
                                         k == 0 ? in_.u_prev : Uv(stages_[k - 1].u_trial))) {
          return std::numeric_limits<double>::infinity();
        }
      }
      if (k >= 1) {
        Soft e;
        soft_distances(ms(), s.x_trial(iy), s.s_hi_trial, s.s_lo_trial, e);
        value += set.road_penalty * (s.s_hi_trial + s.s_lo_trial) - mu * std::log(e.prod());
      }
    }
    return std::isfinite(value) ? value : std::numeric_limits<double>::infinity();
  }

  // Subtracts mu times the logarithms of the bounded rate sides' distances of input u after
  // `before` from `value`; false when one is not positive (outside the bounds).
  bool add_rate_barrier(double& value, double mu, const Uv& u, const Uv& before) const {
    Uv r_lo, r_hi;
    InteriorPointStep<M>::rate_distances(ms(), u, before, r_lo, r_hi);
    for (int i = 0; i < nu; ++i) {
      if (std::isfinite(ms().input_rate_lower(i))) {
        if (!(r_lo(i) > 0)) return false;
        value -= mu * std::log(r_lo(i));
      }
      if (std::isfinite(ms().input_rate_upper(i))) {
        if (!(r_hi(i) > 0)) return false;
        value -= mu * std::log(r_hi(i));
      }
    }
    return true;
  }

  // Narrows a trial input's bounds [lo, hi] at stage k to the fraction-to-boundary region of the
  // bounded rate sides, after the trial's input before (the input bounds win where they part).
  void keep_rates(int k, double keep, Uv& lo, Uv& hi) const {
    const Stage& s = stages_[k];
    const Uv before = k == 0 ? in_.u_prev : Uv(stages_[k - 1].u_trial);
    for (int i = 0; i < nu; ++i) {
      if (std::isfinite(ms().input_rate_lower(i))) {
        lo(i) = std::max(lo(i), before(i) + ms().dt * ms().input_rate_lower(i) + keep * s.r_lo(i));
      }
      if (std::isfinite(ms().input_rate_upper(i))) {
        hi(i) = std::min(hi(i), before(i) + ms().dt * ms().input_rate_upper(i) - keep * s.r_hi(i));
      }
      if (lo(i) > hi(i)) lo(i) = hi(i);
    }
  }

  // Nonlinear forward pass (as in DDP), so every iterate satisfies the dynamics exactly; the
  // inputs and slacks stay within the fraction-to-boundary of their bounds.
  void trial_rollout(double alpha, double fraction) {
    const int n = horizon();
    const double keep = 1.0 - fraction;
    feedback_rollout(problem_.model(), ms().dt, in_.x0, alpha, stages_,
                     [&](int k, const Uv& u) -> Uv {
                       const Stage& s = stages_[k];
                       Uv lo = ms().input_lower + keep * s.d_lo;
                       Uv hi = ms().input_upper - keep * s.d_hi;
                       if (rates()) keep_rates(k, keep, lo, hi);
                       return u.cwiseMax(lo).cwiseMin(hi);
                     });
    for (int k = 1; k <= n; ++k) {
      Stage& s = stages_[k];
      const Soft sig = s.eta.cwiseQuotient(s.e);
      const double dpy = s.x_trial(iy) - s.x(iy);
      // The slack step is linear in the lateral step; follow the actual one.
      const double hi = s.s_hi + (-alpha * s.gs_hi + sig(0) * dpy) / (sig(0) + sig(1));
      const double lo = s.s_lo + (-alpha * s.gs_lo - sig(2) * dpy) / (sig(2) + sig(3));
      s.s_hi_trial =
          std::max({hi, keep * s.s_hi, s.x_trial(iy) - ms().lateral_max + keep * s.e(0)});
      s.s_lo_trial =
          std::max({lo, keep * s.s_lo, ms().lateral_min - s.x_trial(iy) + keep * s.e(2)});
    }
  }

  // Largest step in (0, 1] that keeps the rate distances above (1 - fraction) of their values,
  // along the linear step.
  double rate_step_limit(double fraction) const {
    double alpha = 1.0;
    for (int k = 0; k < horizon(); ++k) {
      const Stage& s = stages_[k];
      alpha = InteriorPointStep<M>::max_step(s.r_lo, s.dr_lo, fraction, alpha);
      alpha = InteriorPointStep<M>::max_step(s.r_hi, s.dr_hi, fraction, alpha);
    }
    return alpha;
  }

  const MpcProblem<M>& problem_;
  const MpcInstance<M>& in_;
  std::vector<Stage>& stages_;
  int max_halvings_;
};

}  // namespace hlmpc::detail
