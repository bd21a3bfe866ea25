/// @file
/// The finite-difference estimate of dR/dz (Eq. 12): one perturbed evaluation per entry of z.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/random.hpp"

namespace hlmpc {

/// The points a finite-difference estimate evaluates, in order: z, then `z + eps_j e_j` for every
/// j, then (central differences) `z - eps_j e_j` for every j.
inline std::vector<Eigen::VectorXd> finite_difference_points(const Eigen::VectorXd& z,
                                                             const Eigen::VectorXd& eps,
                                                             bool central) {
  detail::require(eps.size() == z.size(), "eps size", eps.size(), "must match z");
  std::vector<Eigen::VectorXd> points{z};
  for (int sign : {1, -1}) {
    if (sign < 0 && !central) break;
    for (Eigen::Index j = 0; j < z.size(); ++j) {
      points.push_back(z);
      points.back()(j) += sign * eps(j);
    }
  }
  return points;
}

/// The estimate from the rewards of `finite_difference_points` (same order): forward differences
/// `g_j = (R(z + eps_j e_j) - R(z)) / eps_j` (Eq. 12), or central ones
/// `(R(z + eps_j e_j) - R(z - eps_j e_j)) / (2 eps_j)`. An entry whose eps is 0 gets g_j = 0.
inline Eigen::VectorXd finite_difference_gradient(const Eigen::VectorXd& eps,
                                                  const std::vector<double>& rewards,
                                                  bool central) {
  const Eigen::Index n = eps.size();
  detail::require(static_cast<Eigen::Index>(rewards.size()) == (central ? 2 * n + 1 : n + 1),
                  "reward count", rewards.size(), "must match finite_difference_points");
  Eigen::VectorXd g(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (eps(j) == 0) {
      g(j) = 0;
      continue;
    }
    g(j) = central ? (rewards[1 + j] - rewards[1 + n + j]) / (2 * eps(j))
                   : (rewards[1 + j] - rewards[0]) / eps(j);
  }
  return g;
}

/// Perturbation sizes `eps_j ~ N(0, stddev^2)`, from a seeded stream (spec §5: stddev 1).
inline Eigen::VectorXd perturbation_sizes(Eigen::Index n, Random& random, double stddev = 1.0) {
  Eigen::VectorXd eps(n);
  for (Eigen::Index j = 0; j < n; ++j) eps(j) = stddev * random.normal();
  return eps;
}

}  // namespace hlmpc
