/// @file
/// The active-set solver's stage: its iterate, active set (input, input-rate and road bounds),
/// cost terms, QP step and trial point, on top of what the Riccati recursion reads and writes.
#pragma once

#include <array>

#include <Eigen/Core>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/solvers/detail/riccati.hpp"

namespace hlmpc::detail {

// An input of a stage in the QP: free, or fixed at its lower or upper bound.
enum class Bound : signed char { free, lower, upper };
// Road bound of a stage in the QP: not binding, held at a bound (multiplier in [0, rho]), or
// crossed and paid for (multiplier rho).
enum class Road : signed char { inside, at_upper, above, at_lower, below };

// What a QP's Riccati recursion reads of a stage that the active-set method changes between its
// recursions (the linearisation stays): the QP's gradients and Hessian diagonals with the road
// and rate terms, and the fixed rows.
template <VehicleModel M>
struct RecursionInputs {
  Eigen::Matrix<double, M::nx, 1> qx, hx;
  Eigen::Matrix<double, M::nu, 1> qu, qv, huu, hvv, step;
  std::array<bool, M::nu> fixed{}, follows{};
  bool operator==(const RecursionInputs&) const = default;
};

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
  // Held input-rate bounds of (u_k - u_{k-1}): lower, upper or free. Where the input is free, a
  // held one is a fixed row of the recursion (u_k follows u_{k-1}) and rate_eta the multiplier of
  // the last full QP step. Where the input is on an input bound too (a ramp that reaches the bound
  // gives up its rate bound; this is one met again as the input before moves), it is an
  // augmented-Lagrangian term with an uncapped multiplier estimate (a hard constraint, unlike a
  // held road bound), of the given stiffness, which is zero otherwise.
  std::array<Bound, M::nu> rate{};
  Uv rate_eta = Uv::Zero();
  Uv rate_stiffness = Uv::Zero();
  // Cost gradient and diagonal state Hessian (the QP's, with the road terms, are qx and hx).
  Xv gx_cost = Xv::Zero();
  Uv gu_cost = Uv::Zero(), gv_cost = Uv::Zero();
  Xv hxx = Xv::Zero();
  Uv huu_cost = Uv::Zero(), hvv_cost = Uv::Zero();  // the cost's input Hessians, before rate terms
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
  // What the QP's last recursion read of this stage.
  RecursionInputs<M> recursion_inputs{};
};

// Scales of the current SQP iterate, which the QP's tolerances and road stiffness are relative to.
struct QpScales {
  double hessian = 1.0;  // the largest cost Hessian entry
  double kkt = 1.0;      // of the dual tolerance: the multipliers' typical size
  bool exact = false;    // the step uses the exact Hessian
};

}  // namespace hlmpc::detail
