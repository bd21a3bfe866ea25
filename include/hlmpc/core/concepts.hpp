/// @file
/// The contracts between hlmpc's components, stated once as C++20 concepts.
#pragma once

#include <concepts>

#include "hlmpc/core/types.hpp"

namespace hlmpc {

/// A discrete-time vehicle model.
///
/// It states its dimensions (`nx`, `nu`), which state entry is the lateral position (used by the
/// road bounds of the MPC), the discrete step `x+ = step(x, u, dt)` and its analytic Jacobians
/// `A = d step / d x`, `B = d step / d u`. Models are immutable: `step` and `jacobians` are const,
/// so one model object may be shared between threads. Optionally, a const
/// `jacobian_variables()` returns `std::array<bool, nx + nu>`: which entries of `[x; u]` the
/// Jacobians vary with; the exact-Hessian solvers skip the others (hlmpc/core/numerical_diff.hpp).
template <class M>
concept VehicleModel = requires(const M& m, const State<M>& x, const Input<M>& u, double dt,
                                StateJacobian<M>& a, InputJacobian<M>& b) {
  { M::nx } -> std::convertible_to<int>;
  { M::nu } -> std::convertible_to<int>;
  { M::lateral_position_index } -> std::convertible_to<int>;
  requires M::nx >
  0 && M::nu > 0;
  requires M::lateral_position_index >= 0 && M::lateral_position_index < M::nx;
  { m.step(x, u, dt) } -> std::convertible_to<State<M>>;
  {m.jacobians(x, u, dt, a, b)};
};

/// A vehicle model whose step is a template over the scalar type, so that its Jacobians can be
/// checked against automatic differentiation (hlmpc/testing/check_model.hpp).
template <class M, class T>
concept ScalarGenericModel = VehicleModel<M> &&
    requires(const M& m, const State<M, T>& x, const Input<M, T>& u, double dt) {
  { m.template step<T>(x, u, dt) } -> std::convertible_to<State<M, T>>;
};

}  // namespace hlmpc
