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

}  // namespace hlmpc::testing
