/// @file
/// A seeded random number source whose sequence is the same on every platform and standard
/// library (std::normal_distribution is not), so that a seed names one scenario everywhere.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace hlmpc {

/// splitmix64: decorrelates nearby seeds, e.g. `derive_seed(seed, trial)` for trial streams.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Uniform and normal variates from a 64-bit Mersenne Twister (whose output the C++ standard
/// fixes), transformed here rather than by the standard library's distributions.
class Random {
 public:
  /// A stream for `seed`.
  explicit Random(std::uint64_t seed) : engine_(derive_seed(seed, 0)) {}

  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller; the second variate is kept for the next call).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // in (0, 1]: the logarithm stays finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// Normal with the given mean and standard deviation.
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// An Ornstein-Uhlenbeck process with mean `mean`, stationary standard deviation `stddev` and
/// correlation time `tau` [s], sampled exactly at any step; optionally kept at or above a floor.
class OrnsteinUhlenbeck {
 public:
  /// A process started from its stationary distribution (clamped to the floor).
  OrnsteinUhlenbeck(double mean, double stddev, double tau, Random& random,
                    double floor = -INFINITY)
      : mean_(mean), stddev_(stddev), tau_(tau), floor_(floor) {
    value_ = std::max(floor_, random.normal(mean_, stddev_));
  }
  /// Current value.
  double value() const { return value_; }
  /// Advances by dt [s] and returns the new value.
  double advance(double dt, Random& random) {
    const double a = std::exp(-dt / tau_);
    value_ = mean_ + a * (value_ - mean_) + stddev_ * std::sqrt(1.0 - a * a) * random.normal();
    value_ = std::max(floor_, value_);
    return value_;
  }

 private:
  double mean_, stddev_, tau_, floor_;
  double value_ = 0.0;
};

}  // namespace hlmpc
