/// @file
/// Fixed-size Eigen types derived from a vehicle model's dimensions.
#pragma once

#include <Eigen/Core>

namespace hlmpc {

/// State vector of model M (size M::nx), scalar T.
template <class M, class T = double>
using State = Eigen::Matrix<T, M::nx, 1>;

/// Input vector of model M (size M::nu), scalar T.
template <class M, class T = double>
using Input = Eigen::Matrix<T, M::nu, 1>;

/// Jacobian of the discrete step with respect to the state, d x+ / d x (nx x nx).
template <class M>
using StateJacobian = Eigen::Matrix<double, M::nx, M::nx>;

/// Jacobian of the discrete step with respect to the input, d x+ / d u (nx x nu).
template <class M>
using InputJacobian = Eigen::Matrix<double, M::nx, M::nu>;

/// A trajectory of states, one column per stage (nx x (N + 1)).
template <class M>
using StateTrajectory = Eigen::Matrix<double, M::nx, Eigen::Dynamic>;

/// A trajectory of inputs, one column per stage (nu x N).
template <class M>
using InputTrajectory = Eigen::Matrix<double, M::nu, Eigen::Dynamic>;

}  // namespace hlmpc
