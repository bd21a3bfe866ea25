/// @file
/// Finite-difference estimates of dR/dz: the paper's one perturbed evaluation per entry of z
/// (Eq. 12), and antithetic random directions; centred ranks to shape the rewards they use.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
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

/// Random directions for `antithetic_points`: an n x K matrix of N(0, 1) entries.
inline Eigen::MatrixXd random_directions(Eigen::Index n, int k, Random& random) {
  detail::require(k >= 1, "directions", k, "must be at least 1");
  Eigen::MatrixXd d(n, k);
  for (int c = 0; c < k; ++c) {
    for (Eigen::Index j = 0; j < n; ++j) d(j, c) = random.normal();
  }
  return d;
}

/// The points of an antithetic estimate, in order: x, then `x + sigma d_k` for every column d_k
/// of `directions`, then `x - sigma d_k` for every k.
inline std::vector<Eigen::VectorXd> antithetic_points(const Eigen::VectorXd& x,
                                                      const Eigen::MatrixXd& directions,
                                                      double sigma) {
  detail::require(directions.rows() == x.size(), "directions rows", directions.rows(),
                  "must match x");
  detail::require(std::isfinite(sigma) && sigma > 0, "sigma", sigma, "must be positive");
  std::vector<Eigen::VectorXd> points{x};
  for (double sign : {1.0, -1.0}) {
    for (Eigen::Index k = 0; k < directions.cols(); ++k) {
      points.push_back(x + sign * sigma * directions.col(k));
    }
  }
  return points;
}

/// The antithetic estimate of the gradient of the Gaussian-smoothed reward from the rewards of
/// `antithetic_points` (same order): `sum_k (R(x + sigma d_k) - R(x - sigma d_k)) d_k / (2 K
/// sigma)`. The nominal reward R(x) (first) is not used.
inline Eigen::VectorXd antithetic_gradient(const Eigen::MatrixXd& directions, double sigma,
                                           const std::vector<double>& rewards) {
  const Eigen::Index k = directions.cols();
  detail::require(static_cast<Eigen::Index>(rewards.size()) == 2 * k + 1, "reward count",
                  rewards.size(), "must match antithetic_points");
  Eigen::VectorXd g = Eigen::VectorXd::Zero(directions.rows());
  for (Eigen::Index c = 0; c < k; ++c) {
    g += (rewards[1 + c] - rewards[1 + k + c]) * directions.col(c);
  }
  return g / (2.0 * static_cast<double>(k) * sigma);
}

/// Centred ranks: each value replaced by its rank scaled to [-0.5, 0.5] (ties share their mean
/// rank), so that one reward's magnitude (a long contact) cannot dominate an estimate. One value
/// gets 0.
inline std::vector<double> centred_ranks(const std::vector<double>& values) {
  const std::size_t n = values.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(n, 0.0);
  if (n < 2) return ranks;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && values[order[j + 1]] == values[order[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j);
    for (std::size_t t = i; t <= j; ++t) {
      ranks[order[t]] = mean_rank / static_cast<double>(n - 1) - 0.5;
    }
    i = j + 1;
  }
  return ranks;
}

}  // namespace hlmpc
