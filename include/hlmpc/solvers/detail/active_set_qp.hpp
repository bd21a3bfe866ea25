/// @file
/// The QP of one SQP step of the active-set solver, solved exactly: a primal active-set method on
/// the input bounds and the road bounds' exact penalty, each iteration one Riccati recursion with
/// the active input bounds fixed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/solvers/detail/riccati.hpp"

namespace hlmpc::detail {

// An input of a stage in the QP: free, or fixed at its lower or upper bound.
enum class Bound : signed char { free, lower, upper };
// Road bound of a stage in the QP: not binding, held at a bound (multiplier in [0, rho]), or
// crossed and paid for (multiplier rho).
enum class Road : signed char { inside, at_upper, above, at_lower, below };

// A stage of the active-set solver: its iterate, active set, cost terms, QP step and trial point.
template <VehicleModel M>
struct ActiveSetStage : RiccatiStage<M> {
  using Xv = Eigen::Matrix<double, M::nx, 1>;
  using Uv = Eigen::Matrix<double, M::nu, 1>;

  // Iterate: x_k (k = 0..N, a rollout of the inputs) and u_k (k < N).
  Xv x = Xv::Zero();
  Uv u = Uv::Zero();
  // Active set, and the road multiplier estimate (magnitude) of stages 1..N.
  std::array<Bound, M::nu> bound{};
  Road road = Road::inside;
  double eta = 0;
  // Cost gradient and diagonal state Hessian (the QP's, with the road terms, are qx and hx).
  Xv gx_cost = Xv::Zero();
  Uv gu_cost = Uv::Zero(), gv_cost = Uv::Zero();
  Xv hxx = Xv::Zero();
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

// Scales of the current SQP iterate, which the QP's tolerances and road stiffness are relative to.
struct QpScales {
  double hessian = 1.0;  // the largest cost Hessian entry
  double kkt = 1.0;      // of the dual tolerance: the multipliers' typical size
  bool exact = false;    // the step uses the exact Hessian
};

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
  bool solve(const MpcSettings<M>& mpc, std::vector<Stage>& stages, const QpScales& scales,
             double regularisation) {
    Pass pass{
        mpc,        stages, scales, relative_road_stiffness_ * scales.hessian, max_qp_iterations_,
        recursions_};
    return pass.solve_qp(regularisation);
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
    std::vector<Stage>& stages;
    QpScales scales;
    double stiffness;  // of a held road bound [cost per m^2]
    int max_iterations;
    int& recursions;

    // The active input bounds, as the Riccati recursion fixes them.
    struct ActiveBounds {
      const Pass* qp;
      bool operator()(int k, int i) const { return qp->stages[k].bound[i] != Bound::free; }
      double step(int k, int i) const { return qp->bound_step(qp->stages[k], i); }
    };

    static constexpr double road_tolerance = 1e-9;  // [m]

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
    // input Hessian is not positive definite.
    bool riccati(double regularisation) {
      return detail::riccati<false>(stages, true, scales.exact, regularisation, ActiveBounds{this});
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

    // Frees fixed inputs whose multiplier has the wrong sign: all of them the first time in a QP,
    // then only the most negative one (which guarantees progress when the first release does not).
    bool release_inputs(bool first) {
      const int n = mpc.horizon;
      const double dual_tol = 1e-8 * scales.kkt;
      int worst_k = -1, worst_i = -1;
      double worst = -dual_tol;
      bool changed = false;
      for (int k = 0; k < n; ++k) {
        Stage& s = stages[k];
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
        stages[worst_k].bound[worst_i] = Bound::free;
        changed = true;
      }
      return changed;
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
        Xv dx = Xv::Zero();
        for (int k = 0; k < n; ++k) {
          Stage& s = stages[k];
          for (int i = 0; i < nu; ++i) {
            s.du_qp(i) = s.bound[i] == Bound::free ? 0.0 : bound_step(s, i);
          }
          s.dx_qp = dx;
          dx = s.a * dx + s.b * s.du_qp;
        }
        stages[n].dx_qp = dx;
      }
      classify_free_roads();
      bool released = false;
      for (int q = 0; q < max_iterations; ++q) {
        road_terms();
        ++recursions;
        if (!riccati(regularisation)) return false;
        forward();
        // Longest step along (du - du_qp, dx - dx_qp) before a free input meets a bound or a free
        // road stage meets a road bound.
        double t = 1.0;
        int block_k = -1, block_i = -1;  // block_i = -1: a road bound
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
          }
        }
        if (block_k >= 0) {
          for (int k = 0; k <= n; ++k) {
            Stage& s = stages[k];
            s.du_qp += t * (s.du - s.du_qp);
            s.dx_qp += t * (s.dx - s.dx_qp);
          }
          Stage& b = stages[block_k];
          if (block_i >= 0) {
            const double mid = 0.5 * (mpc.input_lower(block_i) + mpc.input_upper(block_i));
            b.bound[block_i] = b.u(block_i) + b.du_qp(block_i) < mid ? Bound::lower : Bound::upper;
            b.du_qp(block_i) = bound_step(b, block_i);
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
        const bool inputs = release_inputs(!released);
        released = released || inputs;
        if (!roads && !inputs) return true;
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
