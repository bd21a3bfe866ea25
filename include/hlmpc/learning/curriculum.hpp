/// @file
/// Curricula: ordered training stages (scenario settings, reward, number of updates), and the
/// three methods' schedules (spec §5, Algorithm 1).
#pragma once

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "hlmpc/learning/policy.hpp"
#include "hlmpc/learning/rewards.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// One stage of a curriculum.
template <Scenario Sc>
struct TrainingStage {
  std::string name;                ///< e.g. "C1"
  typename Sc::Settings scenario;  ///< where it trains
  Reward reward;                   ///< what it maximises
  int updates = 0;                 ///< how many updates
};

/// An ordered list of stages; the policy and the optimiser state carry over from one to the next.
template <Scenario Sc>
struct Curriculum {
  std::vector<TrainingStage<Sc>> stages;  ///< in training order

  /// Updates over all stages.
  long total_updates() const {
    long n = 0;
    for (const auto& s : stages) n += s.updates;
    return n;
  }
  /// Index of the stage that update `u` (0-based) belongs to; throws past the end.
  int stage_at(long u) const {
    long end = 0;
    for (std::size_t i = 0; i < stages.size(); ++i) {
      end += stages[i].updates;
      if (u < end) return static_cast<int>(i);
    }
    detail::require(false, "update", u, "is past the curriculum's last update");
    return -1;
  }
  /// Throws hlmpc::invalid_argument on an empty curriculum or a stage without updates or reward.
  void validate() const {
    detail::require(!stages.empty(), "stages", 0, "a curriculum needs at least one stage");
    for (std::size_t i = 0; i < stages.size(); ++i) {
      detail::require(stages[i].updates >= 0, ("stages[" + std::to_string(i) + "].updates").c_str(),
                      stages[i].updates, "must be non-negative");
      detail::require(static_cast<bool>(stages[i].reward.evaluate),
                      ("stages[" + std::to_string(i) + "].reward").c_str(), 0, "is empty");
      stages[i].scenario.validate();
    }
  }
};

/// MPC-CRL (and MPC-SE3-CRL): C1 static chance with R_DV, C2 with R_LC (c_c = 1), C3 with R_LC
/// (c_c = 2), `updates[i]` updates each (default 100 / 100 / 100).
template <Scenario Sc>
Curriculum<Sc> crl_curriculum(std::vector<int> updates = {100, 100, 100}) {
  detail::require(updates.size() == 3, "updates count", updates.size(),
                  "the CRL curriculum has 3 stages");
  return {{{"C1", Sc::Settings::curriculum(1), decision_vector_reward(), updates[0]},
           {"C2", Sc::Settings::curriculum(2), lane_change_reward_with(1.0), updates[1]},
           {"C3", Sc::Settings::curriculum(3), lane_change_reward_with(2.0), updates[2]}}};
}

/// MPC-RL: curriculum 3 only (R_LC, c_c = 2) for `updates` updates (default 300, the CRL total).
template <Scenario Sc>
Curriculum<Sc> rl_curriculum(int updates = 300) {
  return {{{"C3", Sc::Settings::curriculum(3), lane_change_reward_with(2.0), updates}}};
}

/// The observation statistics of everything a policy trained over `c` will see: the mixture of
/// all stages' scenarios (`samples` initial observations each), as hlmpc-train normalises.
template <Scenario Sc>
Normalisation normalisation_for(const Curriculum<Sc>& c, int samples = 2000,
                                ObservationFrame frame = ObservationFrame::absolute) {
  Normalisation total;
  total.mean.setZero();
  Observation second = Observation::Zero();
  for (const auto& stage : c.stages) {
    const auto n = Normalisation::of<Sc>(stage.scenario, samples, frame);
    total.mean += n.mean / static_cast<double>(c.stages.size());
    second += (n.scale.cwiseAbs2() + n.mean.cwiseAbs2()) / static_cast<double>(c.stages.size());
  }
  for (int i = 0; i < total.scale.size(); ++i) {
    const double var = second(i) - total.mean(i) * total.mean(i);
    total.scale(i) = var > 1e-9 ? std::sqrt(var) : 1.0;
  }
  return total;
}

}  // namespace hlmpc
