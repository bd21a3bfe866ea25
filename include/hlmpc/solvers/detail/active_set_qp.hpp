/// @file
/// The QP of one SQP step of the active-set solver, solved exactly: a primal active-set method on
/// the input bounds, the input-rate bounds and the road bounds' exact penalty, each iteration one
/// Riccati recursion with the active input bounds and input-rate bounds fixed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/solvers/detail/active_set_stage.hpp"
#include "hlmpc/solvers/detail/riccati.hpp"

namespace hlmpc::detail {

/// The QP of one SQP step of the active-set solver, on the solver's stages: the solver runs the
/// SQP around it (linearisation, globalisation, result) and hands it the stages and the scales.
template <VehicleModel M>
class ActiveSetQp {
 public:
  using Stage = ActiveSetStage<M>;  ///< the stages it works on

  /// `max_qp_iterations` active-set changes per QP, and the road bounds held with stiffness
  /// `road_stiffness` relative to the largest Hessian entry.
  ActiveSetQp(int max_qp_iterations, double road_stiffness) {
    set_options(max_qp_iterations, road_stiffness);
  }

  void set_options(int max_qp_iterations, double road_stiffness) {
    max_qp_iterations_ = max_qp_iterations;
    relative_road_stiffness_ = road_stiffness;
  }

  /// Riccati recursions since the last reset.
  int recursions() const { return recursions_; }
  void reset_recursions() { recursions_ = 0; }

  /// Solves the QP of the stages' current linearisation (their iterate, active set, cost terms
  /// and Jacobians) into their step; false when a reduced Hessian is not positive definite.
  /// `u_prev` is the input before stage 0, which the first input-rate bound is against.
  bool solve(const MpcSettings<M>& mpc, const Input<M>& u_prev, std::vector<Stage>& stages,
             const QpScales& scales, double regularisation) {
    Pass pass{mpc,
              u_prev,
              stages,
              scales,
              relative_road_stiffness_ * scales.hessian,
              relative_road_stiffness_,
              mpc.has_input_rate_bounds(),
              max_qp_iterations_,
              recursions_};
    return pass.solve_qp(regularisation);
  }

  /// Multiplier of the input-rate bound of input i at stage k at the iterate, signed as the
  /// bound's derivative in u_k (positive at an upper bound): the held bound's estimate when the
  /// iterate is on it, else 0.
  static double rate_multiplier(const MpcSettings<M>& mpc, const Input<M>& u_prev,
                                const std::vector<Stage>& stages, int k, int i) {
    const Stage& s = stages[k];
    if (s.rate[i] == Bound::free) return 0.0;
    const double before = k == 0 ? u_prev(i) : stages[k - 1].u(i);
    const double w = s.u(i) - before;
    const bool upper = s.rate[i] == Bound::upper;
    const double bound = mpc.dt * (upper ? mpc.input_rate_upper(i) : mpc.input_rate_lower(i));
    // A step shorter than 1 leaves the iterate near, not on, the bound it holds (1e-5 of the
    // rate range per stage, or of the one finite bound).
    const double band = 1e-5 * mpc.dt * mpc.input_rate_range(i);
    if (std::abs(w - bound) > band) return 0.0;
    return upper ? s.rate_eta(i) : -s.rate_eta(i);
  }

 private:
  static constexpr int nx = M::nx;
  static constexpr int nu = M::nu;
  static constexpr int na = nx + nu;  // augmented state [x_k; u_{k-1}]
  static constexpr int iy = M::lateral_position_index;
  using Xv = Eigen::Matrix<double, nx, 1>;
  using Uv = Eigen::Matrix<double, nu, 1>;
  using Zv = Eigen::Matrix<double, na, 1>;

  // One QP solve: what it reads and writes, and the active-set method on it.
  struct Pass {
    const MpcSettings<M>& mpc;
    const Uv& u_prev;
    std::vector<Stage>& stages;
    QpScales scales;
    double stiffness;           // of a held road bound [cost per m^2]
    double relative_stiffness;  // of a held rate bound, relative to its input's curvature
    bool rates;                 // some input rate is bounded
    int max_iterations;
    int& recursions;

    // The active input bounds and the rate bounds held exactly, as the Riccati recursion fixes
    // them.
    struct ActiveBounds {
      const Pass* qp;
      bool operator()(int k, int i) const {
        const Stage& s = qp->stages[k];
        return s.bound[i] != Bound::free || s.rate[i] != Bound::free;
      }
      double step(int k, int i) const {
        const Stage& s = qp->stages[k];
        return s.bound[i] != Bound::free ? qp->bound_step(s, i) : qp->rate_step(k, i);
      }
      bool follows_previous(int k, int i) const { return qp->held_exactly(qp->stages[k], i); }
    };

    static constexpr double road_tolerance = 1e-9;  // [m]
    static constexpr double rate_tolerance = 1e-9;  // [input unit per stage]

    // Input i before stage k at the QP's current point (u_prev before stage 0), and the rate
    // bound of a side, per stage.
    double before_qp(int k, int i) const {
      return k == 0 ? u_prev(i) : stages[k - 1].u(i) + stages[k - 1].du_qp(i);
    }
    double rate_bound(Bound side, int i) const {
      return mpc.dt * (side == Bound::upper ? mpc.input_rate_upper(i) : mpc.input_rate_lower(i));
    }
    // A held rate bound of a free input is a row of the recursion; of an input on its bound, an
    // augmented-Lagrangian term.
    static bool held_exactly(const Stage& s, int i) {
      return s.rate[i] != Bound::free && s.bound[i] == Bound::free;
    }
    static bool held_by_term(const Stage& s, int i) {
      return s.rate[i] != Bound::free && s.bound[i] != Bound::free;
    }
    // The row of a rate bound held exactly: du_k,i - du_{k-1},i, from the iterate to the bound.
    double rate_step(int k, int i) const {
      const Stage& s = stages[k];
      const double before = k == 0 ? u_prev(i) : stages[k - 1].u(i);
      return rate_bound(s.rate[i], i) - (s.u(i) - before);
    }
    // Holds rate bound i of stage k on the given side, exactly or by a term, as its input is.
    void hold_rate(int k, int i, Bound side, double multiplier) {
      Stage& s = stages[k];
      s.rate[i] = side;
      s.rate_eta(i) = multiplier;
      s.rate_stiffness(i) = 0;
      if (s.bound[i] != Bound::free) s.rate_stiffness(i) = rate_stiffness(k, i);
    }
    // Stiffness of rate bound i of stage k, held from now on: relative to its input's curvature in
    // the last recursion, which dwarfs the cost Hessian's scale where the input steers a long
    // horizon; without the held rate terms of this stage and the next (which reach u_k through
    // the next stage's v-block), or the stiffnesses would compound along a chain of held bounds.
    double rate_stiffness(int k, int i) const {
      const Stage& s = stages[k];
      const double next = k + 1 < mpc.horizon ? stages[k + 1].rate_stiffness(i) : 0.0;
      return relative_stiffness *
             std::max(scales.hessian, s.quu(i, i) - s.rate_stiffness(i) - next);
    }

    // The held rate bounds' augmented-Lagrangian terms on u_k and u_{k-1}: the rate term's
    // structure, (u_k - u_{k-1})^2, which the recursion's v-blocks already carry.
    void rate_terms() {
      const int n = mpc.horizon;
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
        s.huu = s.huu_cost;
        s.hvv = s.hvv_cost;
        for (int i = 0; i < nu; ++i) {
          if (!held_by_term(s, i)) continue;
          const double before = k == 0 ? u_prev(i) : stages[k - 1].u(i);
          const double sign = s.rate[i] == Bound::upper ? 1.0 : -1.0;
          const double w = s.rate_stiffness(i);
          const double g = sign * s.rate_eta(i) + w * (s.u(i) - before - rate_bound(s.rate[i], i));
          s.qu(i) += g;
          s.huu(i) += w;
          if (k > 0) {
            s.qv(i) -= g;
            s.hvv(i) += w;
          }
        }
      }
    }

    // Rate bounds held by a term, after a full QP step: released when the multiplier turns
    // negative, else its estimate is updated. True when the set changed or a held bound is not met
    // yet.
    bool update_held_rates() {
      const int n = mpc.horizon;
      bool changed = false;
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
        for (int i = 0; i < nu; ++i) {
          if (!held_by_term(s, i)) continue;
          const double w = s.u(i) + s.du(i) - before_qp(k, i);
          const double past = w - rate_bound(s.rate[i], i);
          const double outward = s.rate[i] == Bound::upper ? past : -past;
          const double eta = s.rate_eta(i) + s.rate_stiffness(i) * outward;
          if (eta < 0) {
            s.rate[i] = Bound::free;
            s.rate_eta(i) = 0;
            s.rate_stiffness(i) = 0;
            changed = true;
          } else {
            s.rate_eta(i) = eta;
            changed = changed || std::abs(outward) > rate_tolerance;
          }
        }
      }
      return changed;
    }

    // Holds the free rate bounds that the QP's current point violates (a start point that the
    // bounds' projection left outside them).
    void hold_violated_rates() {
      const int n = mpc.horizon;
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
        for (int i = 0; i < nu; ++i) {
          if (s.rate[i] != Bound::free) continue;
          const double w = s.u(i) + s.du_qp(i) - before_qp(k, i);
          const Bound side = w > rate_bound(Bound::upper, i) + rate_tolerance   ? Bound::upper
                             : w < rate_bound(Bound::lower, i) - rate_tolerance ? Bound::lower
                                                                                : Bound::free;
          if (side == Bound::free) continue;
          hold_rate(k, i, side, 0.0);
        }
      }
    }

    // The held rate bounds' representation made consistent with the inputs' active set (which the
    // solver's start and shift set): a stiffness exactly where a bound is held by a term.
    void settle_held_rates() {
      const int n = mpc.horizon;
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
        for (int i = 0; i < nu; ++i) {
          if (held_exactly(s, i)) {
            s.rate_stiffness(i) = 0;
          } else if (held_by_term(s, i) && s.rate_stiffness(i) == 0) {
            s.rate_stiffness(i) = rate_stiffness(k, i);
          }
        }
      }
    }

    // The QP's state gradient and Hessian diagonal: the cost's, plus the road terms of the active
    // set (a crossed bound costs rho per metre; a held one has an augmented-Lagrangian term).
    void road_terms() {
      const int n = mpc.horizon;
      const double rho = mpc.road_penalty, w = stiffness;
      for (int k = 0; k <= n; ++k) {
        Stage& s = stages[k];
        s.qx = s.gx_cost;
        s.hx = s.hxx;
        s.qu = s.gu_cost;
        s.qv = s.gv_cost;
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
            s.qx(iy) += s.eta + w * (s.x(iy) - mpc.lateral_max);
            s.hx(iy) += w;
            break;
          case Road::at_lower:
            s.qx(iy) -= s.eta + w * (mpc.lateral_min - s.x(iy));
            s.hx(iy) += w;
            break;
        }
      }
    }

    // Riccati recursion of the QP with the active input bounds fixed at their bounds; the policy
    // du_k = K_k dz_k + k_k has zero feedback in the fixed inputs. Returns false when a reduced
    // input Hessian is not positive definite. After the QP's first recursion, only the stages
    // from the last one whose inputs changed down to stage 0 are recomputed: an active-set change
    // is one stage's, and a backward recursion's later stages do not depend on it, so they would
    // come out the same to the bit (the rate-limited MPC's blocking bounds are mostly early).
    bool riccati(double regularisation, bool first) {
      const int n = mpc.horizon;
      const ActiveBounds fixed{this};
      int from = first ? n : -1;
      for (int k = n; k >= 0; --k) {
        Stage& s = stages[k];
        RecursionInputs<M> in{s.qx, s.hx, s.qu, s.qv, s.huu, s.hvv, Uv::Zero(), {}, {}};
        for (int i = 0; k < n && i < nu; ++i) {
          in.fixed[i] = fixed(k, i);
          if (!in.fixed[i]) continue;
          in.step(i) = fixed.step(k, i);
          in.follows[i] = fixed.follows_previous(k, i);
        }
        if (from < k && !(in == s.recursion_inputs)) from = k;
        s.recursion_inputs = in;
      }
      if (from < 0) from = 0;  // nothing changed: stage 0 again, for the policy's first step
      return detail::riccati<false>(stages, true, scales.exact, regularisation, fixed, from);
    }

    // Forward pass of the QP: the step, and the input gradient of the QP's Lagrangian (minus the
    // bound multipliers), whose sign tests the fixed inputs.
    void forward() {
      const int n = mpc.horizon;
      Zv dz = Zv::Zero();
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
        s.dx = dz.template head<nx>();
        s.du = s.gain * dz + s.feedforward;
        s.input_gradient = s.quu * s.du + s.quz * dz + s.qu_total;
        Zv next;
        next.template head<nx>() = s.a * s.dx + s.b * s.du;
        next.template tail<nu>() = s.du;
        dz = next;
      }
      stages[n].dx = dz.template head<nx>();
    }

    double bound_step(const Stage& s, int i) const {
      return (s.bound[i] == Bound::lower ? mpc.input_lower(i) : mpc.input_upper(i)) - s.u(i);
    }

    // Frees the fixed rows (input bounds, rate bounds held exactly) whose multiplier has the wrong
    // sign: all of them the first time in a QP, then only the most negative one (which guarantees
    // progress when the first release does not). A rate bound held exactly keeps its multiplier.
    bool release_inputs(bool first) {
      const int n = mpc.horizon;
      const double dual_tol = 1e-8 * scales.kkt;
      int worst_k = -1, worst_i = -1;
      double worst = -dual_tol;
      bool changed = false;
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
        for (int i = 0; i < nu; ++i) {
          const bool exact_rate = held_exactly(s, i);
          if (s.bound[i] == Bound::free && !exact_rate) continue;
          // Multiplier of the bound: +g at a lower bound, -g at an upper one (of the input, or of
          // the rate, which the row's u_k enters with the same sign).
          const Bound side = exact_rate ? s.rate[i] : s.bound[i];
          const double lambda = side == Bound::lower ? s.input_gradient(i) : -s.input_gradient(i);
          if (exact_rate) s.rate_eta(i) = std::max(lambda, 0.0);
          if (lambda >= -dual_tol) continue;
          if (first) {
            release(k, i);
            changed = true;
          } else if (lambda < worst) {
            worst = lambda;
            worst_k = k;
            worst_i = i;
          }
        }
      }
      if (worst_k >= 0) {
        release(worst_k, worst_i);
        changed = true;
      }
      return changed;
    }

    // Frees row i of stage k: its input bound (a rate bound held there by a term is then held
    // exactly), or else its rate bound.
    void release(int k, int i) {
      Stage& s = stages[k];
      if (s.bound[i] != Bound::free) {
        s.bound[i] = Bound::free;
        s.rate_stiffness(i) = 0;
      } else {
        s.rate[i] = Bound::free;
        s.rate_eta(i) = 0;
      }
    }

    // Held road bounds after a full QP step: released when the multiplier turns negative, paid for
    // when it exceeds the penalty, else its augmented-Lagrangian estimate is updated. True when
    // the set changed or a held bound's multiplier has not settled yet.
    bool update_held_roads() {
      const int n = mpc.horizon;
      bool changed = false;
      const double rho = mpc.road_penalty, w = stiffness;
      for (int k = 1; k <= n; ++k) {
        Stage& s = stages[k];
        if (s.road != Road::at_upper && s.road != Road::at_lower) continue;
        const double py = s.x(iy) + s.dx(iy);
        const double outward =
            s.road == Road::at_upper ? py - mpc.lateral_max : mpc.lateral_min - py;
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
      const int n = mpc.horizon;
      for (int k = 1; k <= n; ++k) {
        Stage& s = stages[k];
        if (s.road == Road::at_upper || s.road == Road::at_lower) continue;
        const double py = s.x(iy) + s.dx_qp(iy);
        s.road = py > mpc.lateral_max + road_tolerance   ? Road::above
                 : py < mpc.lateral_min - road_tolerance ? Road::below
                                                         : Road::inside;
        s.eta = s.road == Road::inside ? 0.0 : mpc.road_penalty;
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
      const int n = mpc.horizon;
      {
        if (rates) settle_held_rates();
        Xv dx = Xv::Zero();
        for (int k = 0; k < n; ++k) {
          Stage& s = stages[k];
          for (int i = 0; i < nu; ++i) {
            s.du_qp(i) = s.bound[i] == Bound::free ? 0.0 : bound_step(s, i);
            if (rates && held_exactly(s, i)) {
              s.du_qp(i) = (k == 0 ? 0.0 : stages[k - 1].du_qp(i)) + rate_step(k, i);
            }
          }
          s.dx_qp = dx;
          dx = s.a * dx + s.b * s.du_qp;
        }
        stages[n].dx_qp = dx;
      }
      classify_free_roads();
      if (rates) hold_violated_rates();
      bool released = false;
      for (int q = 0; q < max_iterations; ++q) {
        road_terms();
        if (rates) rate_terms();
        ++recursions;
        if (!riccati(regularisation, q == 0)) return false;
        forward();
        // Longest step along (du - du_qp, dx - dx_qp) before a free input meets a bound or a free
        // road stage meets a road bound.
        double t = 1.0;
        int block_k = -1, block_i = -1;  // block_i = -1: a road bound
        Bound block_rate = Bound::free;  // the side of a blocking rate bound
        for (int k = 0; k < n; ++k) {
          const Stage& s = stages[k];
          for (int i = 0; i < nu; ++i) {
            if (s.bound[i] != Bound::free) continue;
            const double d = s.du(i) - s.du_qp(i), v = s.u(i) + s.du_qp(i);
            const double room = d < 0 ? mpc.input_lower(i) - v : mpc.input_upper(i) - v;
            if (d != 0 && room / d < t) {
              t = std::max(room / d, 0.0);
              block_k = k;
              block_i = i;
            }
          }
        }
        for (int k = 0; rates && k < n; ++k) {
          const Stage& s = stages[k];
          for (int i = 0; i < nu; ++i) {
            if (s.rate[i] != Bound::free) continue;
            const double d_before = k == 0 ? 0.0 : stages[k - 1].du(i) - stages[k - 1].du_qp(i);
            const double d = s.du(i) - s.du_qp(i) - d_before;
            const double w = s.u(i) + s.du_qp(i) - before_qp(k, i);
            const double room =
                d < 0 ? rate_bound(Bound::lower, i) - w : rate_bound(Bound::upper, i) - w;
            if (d != 0 && room / d < t) {
              t = std::max(room / d, 0.0);
              block_k = k;
              block_i = i;
              block_rate = d < 0 ? Bound::lower : Bound::upper;
            }
          }
        }
        for (int k = 1; k <= n; ++k) {
          const Stage& s = stages[k];
          if (s.road == Road::at_upper || s.road == Road::at_lower) continue;
          const double d = s.dx(iy) - s.dx_qp(iy), p = s.x(iy) + s.dx_qp(iy);
          double room = 0;
          if (s.road == Road::inside) {
            room = d > 0 ? mpc.lateral_max - p : mpc.lateral_min - p;
          } else if (s.road == Road::above && d < 0) {
            room = mpc.lateral_max - p;
          } else if (s.road == Road::below && d > 0) {
            room = mpc.lateral_min - p;
          } else {
            continue;
          }
          if (d != 0 && room / d < t) {
            t = std::max(room / d, 0.0);
            block_k = k;
            block_i = -1;
            block_rate = Bound::free;
          }
        }
        if (block_k >= 0) {
          for (int k = 0; k <= n; ++k) {
            Stage& s = stages[k];
            s.du_qp += t * (s.du - s.du_qp);
            s.dx_qp += t * (s.dx - s.dx_qp);
          }
          Stage& b = stages[block_k];
          if (block_rate != Bound::free) {
            hold_rate(block_k, block_i, block_rate, 0.0);
          } else if (block_i >= 0) {
            const double mid = 0.5 * (mpc.input_lower(block_i) + mpc.input_upper(block_i));
            b.bound[block_i] = b.u(block_i) + b.du_qp(block_i) < mid ? Bound::lower : Bound::upper;
            b.du_qp(block_i) = bound_step(b, block_i);
            // A ramp that ends on the bound: the input bound is held instead of the rate bound,
            // which is held again (by a term) if the input before moves beyond it.
            if (b.rate[block_i] != Bound::free) {
              b.rate[block_i] = Bound::free;
              b.rate_eta(block_i) = 0;
              b.rate_stiffness(block_i) = 0;
            }
          } else {
            const bool upper = b.x(iy) + b.dx_qp(iy) > 0.5 * (mpc.lateral_min + mpc.lateral_max);
            b.eta = b.road == Road::inside ? 0.0 : mpc.road_penalty;
            b.road = upper ? Road::at_upper : Road::at_lower;
          }
          continue;
        }
        for (int k = 0; k <= n; ++k) {
          stages[k].du_qp = stages[k].du;
          stages[k].dx_qp = stages[k].dx;
        }
        const bool roads = update_held_roads();
        const bool held_rates = rates && update_held_rates();
        // Under rate bounds only the most negative one, from the first release on: freeing all of
        // them at once made the steps that follow hold most of them again, one recursion each
        // (docs/benchmarks.md).
        const bool inputs = release_inputs(!released && !rates);
        released = released || inputs;
        if (!roads && !held_rates && !inputs) return true;
      }
      // Cut short: the last step is still used; the forward pass projects it into the bounds.
      return true;
    }
  };

  int max_qp_iterations_ = 250;
  double relative_road_stiffness_ = 1e4;
  int recursions_ = 0;  // Riccati recursions since the last reset
};

}  // namespace hlmpc::detail
