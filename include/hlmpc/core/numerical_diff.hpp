/// @file
/// Central-difference Jacobians of a model's step, for checks and for models without analytic ones.
#pragma once

#include <algorithm>
#include <cmath>

#include "hlmpc/core/concepts.hpp"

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
