/// @file
/// The active-set solver's globalisation: a backtracking search on the exact-penalty cost along
/// the nonlinear forward pass, whose inputs are projected into their bounds and the rate windows.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/solvers/detail/active_set_stage.hpp"
#include "hlmpc/solvers/detail/line_search.hpp"
#include "hlmpc/solvers/detail/stage_terms.hpp"

namespace hlmpc::detail {

/// The line search on the active-set solver's stages, which the solver hands it with the problem
/// and the instance: a view, made for each search.
template <VehicleModel M>
class ActiveSetLineSearch {
 public:
  using Stage = ActiveSetStage<M>;  ///< the stages it works on

  /// A search for `problem`'s instance `in` on `stages`, of at most `max_halvings` + 1 trials.
  ActiveSetLineSearch(const MpcProblem<M>& problem, const MpcInstance<M>& in,
                      std::vector<Stage>& stages, int max_halvings)
      : problem_(problem), in_(in), stages_(stages), max_halvings_(max_halvings) {}

  /// Directional derivative of the exact-penalty cost along the QP step.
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

  /// Backtracking on the exact-penalty cost along the nonlinear forward pass, its inputs projected
  /// into their bounds; returns the accepted step length, or 0 with the iterate unchanged.
  double search(double slope) {
    const int n = horizon();
    for (int k = 0; k <= n; ++k) {
      Stage& s = stages_[k];
      s.x_trial = s.x;
      if (k < n) s.u_trial = s.u;
    }
    const bool rates = ms().has_input_rate_bounds();
    double step_length = 1.0;
    const auto project = [&](int k, const Uv& u) -> Uv {
      if (!rates) return u.cwiseMax(ms().input_lower).cwiseMin(ms().input_upper);
      // A rate the QP holds moves to its bound linearly in the step length, and so meets it
      // exactly at a full step, as a fixed input meets its bound.
      const Stage& s = stages_[k];
      const Uv before = k == 0 ? in_.u_prev : Uv(stages_[k - 1].u_trial);
      const Uv before_now = k == 0 ? in_.u_prev : Uv(stages_[k - 1].u);
      Uv held = u;
      for (int i = 0; i < nu; ++i) {
        if (s.rate[i] == Bound::free) continue;
        const double rate =
            s.rate[i] == Bound::upper ? ms().input_rate_upper(i) : ms().input_rate_lower(i);
        const double w = s.u(i) - before_now(i);
        held(i) = before(i) + w + step_length * (ms().dt * rate - w);
      }
      return ms().project_input(held, before);
    };
    return backtracking(trial_merit(), slope, max_halvings_, [&](double alpha) {
      step_length = alpha;
      feedback_rollout(problem_.model(), ms().dt, in_.x0, alpha, stages_, project);
      return trial_merit();
    });
  }

 private:
  static constexpr int nu = M::nu;
  static constexpr int iy = M::lateral_position_index;
  using Uv = typename Stage::Uv;

  const MpcSettings<M>& ms() const { return problem_.settings(); }
  int horizon() const { return problem_.horizon(); }

  // Exact-penalty cost of the trial point.
  double trial_merit() const {
    const int n = horizon();
    const auto& set = ms();
    double value = 0;
    for (int k = 0; k <= n; ++k) {
      const Stage& s = stages_[k];
      const Uv* before = k == n ? nullptr : k == 0 ? &in_.u_prev : &stages_[k - 1].u_trial;
      add_trial_stage_cost(value, set, in_, k, s, before);
      if (k >= 1) value += set.road_penalty * problem_.road_violation(s.x_trial(iy));
    }
    return std::isfinite(value) ? value : std::numeric_limits<double>::infinity();
  }

  const MpcProblem<M>& problem_;
  const MpcInstance<M>& in_;
  std::vector<Stage>& stages_;
  int max_halvings_;
};

}  // namespace hlmpc::detail
