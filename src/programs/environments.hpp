// The closed-loop worlds of the Python module's environments (hlmpc.LaneChangeEnv and
// hlmpc.DecisionEnv), compiled once in the programs library (environments.cpp), where the
// evaluation already instantiates the same closed loop for the same scenarios and solvers.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>

#include "hlmpc/closed_loop/decision_environment.hpp"
#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/learning/policy.hpp"
#include "programs/options.hpp"

namespace programs {

/// An episode with one decision vector held from t = 0, and its rewards.
struct FixedDecisionRollout {
  hlmpc::Episode<Car> episode;
  double r_dv = 0;  ///< the decision reward
  double r_lc = 0;  ///< the lane-change reward (curricula 2 and 3; NaN in curriculum 1)
};

/// The observation at t = 0 of scenario `seed` of the options' scenario and curriculum.
hlmpc::Observation initial_observation(const CommonOptions& o, std::uint64_t seed);

/// Runs scenario `seed` of the options' world (scenario, curriculum, MPC, goal, solver) with z,
/// read in `layout`, held over the episode; `record` keeps the episode's log. Throws
/// std::invalid_argument for a z of the wrong size or with a non-finite entry.
FixedDecisionRollout roll_out_fixed_decision(const CommonOptions& o, hlmpc::LayoutKind layout,
                                             const Eigen::VectorXd& z, std::uint64_t seed,
                                             bool record);

/// hlmpc::DecisionEnvironment of one of the programs' scenario and solver types.
class AnyDecisionEnvironment {
 public:
  virtual ~AnyDecisionEnvironment() = default;
  /// Starts scenario `seed`: DecisionEnvironment::reset.
  virtual hlmpc::TimedObservation reset(std::uint64_t seed) = 0;
  /// Advances one decision period with z: DecisionEnvironment::step.
  virtual hlmpc::DecisionStep step(const Eigen::VectorXd& z) = 0;
  /// The decisions taken so far in the episode.
  virtual int decisions() const = 0;
};

/// The decision environment of the options' world (scenario, curriculum, MPC, solver) with
/// `options` (layout, decision period, rewards, episode).
std::unique_ptr<AnyDecisionEnvironment> make_decision_environment(
    const CommonOptions& o, const hlmpc::DecisionEnvironmentOptions& options);

}  // namespace programs
