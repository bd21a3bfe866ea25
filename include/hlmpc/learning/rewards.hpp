/// @file
/// The rewards of spec §5: R_DV (Eq. 10), which judges the decision vector itself, and R_LC
/// (Eq. 9), which judges the closed-loop lane change. Users may pass any callable with the same
/// signature instead.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/learning/policy.hpp"

namespace hlmpc {

/// What a reward may look at: the decision vector, its layout, the initial observation, the
/// MPC's road bounds, and the closed-loop episode (null when the reward said it needs none).
struct RewardContext {
  const Eigen::VectorXd& z;        ///< decision vector (unclamped)
  LayoutKind layout;               ///< how to read z
  const Observation& observation;  ///< initial observation (unnormalised)
  Eigen::Vector2d lateral_bounds;  ///< MPC bounds on p_y [m]
  /// Summary of the closed-loop episode, or null.
  struct EpisodeSummary {
    Outcome outcome;            ///< success / collision / time-out
    bool merged;                ///< merge condition reached (possibly after a contact)
    double collision_speed_sq;  ///< sum of v_x^2 over the steps in contact
    double duration;            ///< [s]
  };
  const EpisodeSummary* episode;  ///< null when no rollout was run
};

/// A reward: a function of the context, and whether it needs the closed-loop episode (R_DV does
/// not: the trainer then skips the perturbed rollouts, which cannot change it).
struct Reward {
  std::function<double(const RewardContext&)> evaluate;  ///< the reward
  bool needs_episode = true;                             ///< whether `evaluate` reads the episode
};

/// Coefficients of R_DV (Eq. 10), spec §5 defaults.
struct DecisionRewardWeights {
  double c_x = 1.0;     ///< on |p_x,tra - p_x^c(0)|
  double c_y = 2.0;     ///< on the distance of p_y,tra outside the road bounds
  double c_t = 1.0;     ///< on |t_tra|
  double c_dt = 5.0;    ///< on the distance of t_tra outside [t_min, t_max]
  double c_dphi = 5.0;  ///< on the distance of phi_tra outside [-phi_max, phi_max]
  double c_q = 1.0;     ///< on each negative Q_max entry's magnitude
  double t_min = 0.0;   ///< [s]
  double t_max = 15.0;  ///< episode duration [s]
  double phi_max = std::numbers::pi / 2;  ///< feasible heading range [rad]
};

namespace detail {
inline double outside(double v, double lo, double hi) {
  return std::max({0.0, v - hi, lo - v});
}
}  // namespace detail

/// R_DV of Eq. 10 (a penalty, <= 0).
inline double decision_reward(const RewardContext& c, const DecisionRewardWeights& w = {}) {
  const bool aug = c.layout == LayoutKind::augmented;
  const double px = c.z(0), py = c.z(1), phi = c.z(2), t = aug ? c.z(12) : c.z(3);
  double r = -w.c_x * std::abs(px - c.observation(4));
  r -= w.c_y * detail::outside(py, c.lateral_bounds(0), c.lateral_bounds(1));
  r -= w.c_t * std::abs(t);
  r -= w.c_dt * detail::outside(t, w.t_min, w.t_max);
  r -= w.c_dphi * detail::outside(phi, -w.phi_max, w.phi_max);
  if (aug) {
    for (int i = 6; i < 12; ++i) r -= w.c_q * std::max(0.0, -c.z(i));
  }
  return r;
}

/// R_LC of Eq. 9: `R_max` when the ego merged, minus `c_c` times the sum of `v_x^2` over the
/// steps in contact (a contact does not stop the rollout).
inline double lane_change_reward(const RewardContext& c, double collision_weight,
                                 double r_max = 100.0) {
  detail::require(c.episode != nullptr, "episode", 0, "R_LC needs the closed-loop episode");
  return (c.episode->merged ? r_max : 0.0) - collision_weight * c.episode->collision_speed_sq;
}

/// R_DV as a Reward (needs no rollout).
inline Reward decision_vector_reward(DecisionRewardWeights w = {}) {
  return {[w](const RewardContext& c) { return decision_reward(c, w); }, false};
}

/// R_LC as a Reward with collision weight c_c (1 in curriculum 2, 2 in curriculum 3).
inline Reward lane_change_reward_with(double collision_weight, double r_max = 100.0) {
  detail::require(std::isfinite(collision_weight) && collision_weight >= 0, "collision_weight",
                  collision_weight, "must be non-negative");
  return {[=](const RewardContext& c) { return lane_change_reward(c, collision_weight, r_max); },
          true};
}

}  // namespace hlmpc
