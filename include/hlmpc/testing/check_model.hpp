/// @file
/// Checks a user can run on their own model: analytic Jacobians against central differences and
/// against forward-mode automatic differentiation (Eigen's AutoDiffScalar).
#pragma once

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/numerical_diff.hpp"

namespace hlmpc::testing {

/// Largest relative deviation `|a - b| / max(1, |b|)` over all entries.
template <class A, class B>
double max_relative_error(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return ((a - b).array().abs() / b.array().abs().max(1.0)).maxCoeff();
}

/// Analytic Jacobians compared with central differences at (x, u): the largest relative error.
template <VehicleModel M>
double jacobian_error_vs_central_differences(const M& model, const State<M>& x, const Input<M>& u,
                                             double dt) {
  StateJacobian<M> a, a_num;
  InputJacobian<M> b, b_num;
  model.jacobians(x, u, dt, a, b);
  numerical_jacobians(model, x, u, dt, a_num, b_num);
  return std::max(max_relative_error(a, a_num), max_relative_error(b, b_num));
}

/// The Jacobians of `model.step` by forward-mode automatic differentiation.
template <class M>
requires ScalarGenericModel<M, Eigen::AutoDiffScalar<Eigen::Matrix<double, M::nx + M::nu, 1>>>
void autodiff_jacobians(const M& model, const State<M>& x, const Input<M>& u, double dt,
                        StateJacobian<M>& a, InputJacobian<M>& b) {
  constexpr int n = M::nx + M::nu;
  using Derivative = Eigen::Matrix<double, n, 1>;
  using Ad = Eigen::AutoDiffScalar<Derivative>;
  State<M, Ad> xa;
  Input<M, Ad> ua;
  for (int i = 0; i < M::nx; ++i) xa(i) = Ad(x(i), n, i);
  for (int i = 0; i < M::nu; ++i) ua(i) = Ad(u(i), n, M::nx + i);
  const State<M, Ad> next = model.template step<Ad>(xa, ua, dt);
  for (int r = 0; r < M::nx; ++r) {
    Derivative d = next(r).derivatives();
    if (d.size() == 0) d = Derivative::Zero();  // an output that depends on no input
    a.row(r) = d.template head<M::nx>().transpose();
    b.row(r) = d.template tail<M::nu>().transpose();
  }
}

/// Analytic Jacobians compared with automatic differentiation: the largest relative error.
template <class M>
double jacobian_error_vs_autodiff(const M& model, const State<M>& x, const Input<M>& u, double dt) {
  StateJacobian<M> a, a_ad;
  InputJacobian<M> b, b_ad;
  model.jacobians(x, u, dt, a, b);
  autodiff_jacobians(model, x, u, dt, a_ad, b_ad);
  return std::max(max_relative_error(a, a_ad), max_relative_error(b, b_ad));
}

/// The first entry of `[x; u]` that the model declares its Jacobians do not vary with
/// (`jacobian_variables()`) but whose change moves them at (x, u), tried with small and large
/// changes; -1 when the declaration holds there. A wrong declaration makes the exact Hessian
/// wrong, so a model that declares one should pass this at many points.
template <VehicleModel M>
int undeclared_jacobian_variable(const M& model, const State<M>& x, const Input<M>& u, double dt) {
  const auto varies = jacobian_variables(model);
  StateJacobian<M> a, ap;
  InputJacobian<M> b, bp;
  model.jacobians(x, u, dt, a, b);
  for (int j = 0; j < M::nx + M::nu; ++j) {
    if (varies[j]) continue;
    for (const double change : {1e-7, 1e-3, 0.1, 1.0, 10.0}) {
      State<M> xp = x;
      Input<M> up = u;
      (j < M::nx ? xp(j) : up(j - M::nx)) += change;
      model.jacobians(xp, up, dt, ap, bp);
      if (ap != a || bp != b) return j;
    }
  }
  return -1;
}

}  // namespace hlmpc::testing
