/// @file
/// Central-difference Jacobians of a model's step, for checks and for models without analytic ones.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/symmetrise.hpp"

namespace hlmpc {

/// Central-difference Jacobians of `model.step` at (x, u); the step of entry i is
/// `relative_step * max(1, |value_i|)`.
template <VehicleModel M>
void numerical_jacobians(const M& model, const State<M>& x, const Input<M>& u, double dt,
                         StateJacobian<M>& a, InputJacobian<M>& b, double relative_step = 1e-6) {
  for (int i = 0; i < M::nx; ++i) {
    const double h = relative_step * std::max(1.0, std::abs(x(i)));
    State<M> xp = x, xm = x;
    xp(i) += h;
    xm(i) -= h;
    a.col(i) = (model.step(xp, u, dt) - model.step(xm, u, dt)) / (2.0 * h);
  }
  for (int i = 0; i < M::nu; ++i) {
    const double h = relative_step * std::max(1.0, std::abs(u(i)));
    Input<M> up = u, um = u;
    up(i) += h;
    um(i) -= h;
    b.col(i) = (model.step(x, up, dt) - model.step(x, um, dt)) / (2.0 * h);
  }
}

}  // namespace hlmpc

namespace hlmpc {

/// Which entries of `[x; u]` the model's Jacobians vary with: its `jacobian_variables()` where it
/// declares them (an optional member, see VehicleModel), else all of them.
template <VehicleModel M>
std::array<bool, M::nx + M::nu> jacobian_variables(const M& model) {
  if constexpr (requires {
                  {
                    model.jacobian_variables()
                    } -> std::convertible_to<std::array<bool, M::nx + M::nu>>;
                }) {
    return model.jacobian_variables();
  } else {
    std::array<bool, M::nx + M::nu> all{};
    all.fill(true);
    return all;
  }
}

/// Curvature of the dynamics weighted by a costate: the Hessian of `lambda' step(x, u)` with
/// respect to `[x; u]`, by forward differences of the model's analytic Jacobians (`a`, `b` are
/// the Jacobians at (x, u)); symmetrised. Used for exact-Hessian Newton steps with any model.
/// The directions the Jacobians do not vary with (jacobian_variables) are zero without a
/// difference: on the bicycles, three of eight, which the exact Hessian paid for in every stage
/// of every iteration.
template <VehicleModel M>
Eigen::Matrix<double, M::nx + M::nu, M::nx + M::nu> weighted_dynamics_curvature(
    const M& model, const State<M>& x, const Input<M>& u, double dt, const State<M>& lambda,
    const StateJacobian<M>& a, const InputJacobian<M>& b) {
  constexpr int nx = M::nx, n = M::nx + M::nu;
  StateJacobian<M> ap;
  InputJacobian<M> bp;
  Eigen::Matrix<double, n, n> h;
  const std::array<bool, n> varies = jacobian_variables(model);
  for (int j = 0; j < n; ++j) {
    if (!varies[j]) {
      h.col(j).setZero();
      continue;
    }
    State<M> xp = x;
    Input<M> up = u;
    const double step = 1e-7 * std::max(1.0, std::abs(j < nx ? x(j) : u(j - nx)));
    if (j < nx) {
      xp(j) += step;
    } else {
      up(j - nx) += step;
    }
    model.jacobians(xp, up, dt, ap, bp);
    h.col(j).template head<nx>() = (ap - a).transpose() * lambda / step;
    h.col(j).template tail<M::nu>() = (bp - b).transpose() * lambda / step;
  }
  detail::symmetrise(h);
  return h;
}

}  // namespace hlmpc
