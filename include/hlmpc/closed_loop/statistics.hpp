/// @file
/// Small statistics for evaluation reports: Wilson score intervals and quantiles.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace hlmpc {

/// Wilson score interval of a binomial proportion `successes / trials` at `z` standard errors
/// (1.96: 95 %). Returns [0, 1] for zero trials.
inline Eigen::Vector2d wilson_interval(int successes, int trials, double z = 1.959963984540054) {
  if (trials <= 0) return {0.0, 1.0};
  const double n = trials, p = static_cast<double>(successes) / n, z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

/// The q-quantile (q in [0, 1]) of `values` by linear interpolation between order statistics;
/// NaN for an empty sample. Sorts its argument.
inline double quantile(std::vector<double>& values, double q) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * (values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - lo) * (values[hi] - values[lo]);
}

}  // namespace hlmpc
