/// @file
/// A square matrix made symmetric in place: the Riccati recursion's value function and the exact
/// Hessian's curvature, at every stage of every iteration.
#pragma once

#include <Eigen/Core>

namespace hlmpc::detail {

/// `m` replaced by (m + m') / 2, each pair of entries computed once and without a temporary: the
/// same values as `0.5 * (m + m.transpose())` (a sum's order does not change it, and the diagonal
/// stays).
template <int n>
void symmetrise(Eigen::Matrix<double, n, n>& m) {
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) m(i, j) = m(j, i) = 0.5 * (m(i, j) + m(j, i));
  }
}

}  // namespace hlmpc::detail
