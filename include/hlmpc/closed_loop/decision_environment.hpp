/// @file
/// A step-wise environment over the decisions of an episode, in the conventions of Gymnasium
/// (without needing it): reset(seed) gives the first observation, step(z) takes decision z and
/// advances the closed loop by one decision period. For RL methods that choose z themselves
/// (PPO, SAC) on the same MPC, scenarios and rewards as the trainer.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/closed_loop/decision.hpp"
#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// The observation a DecisionEnvironment returns: Eq. 8 of the current scene (10 entries), then
/// the episode time [s].
using TimedObservation = Eigen::Matrix<double, 11, 1>;

/// What one step of a DecisionEnvironment returns.
struct DecisionStep {
  TimedObservation observation = TimedObservation::Zero();  ///< at the next decision (or end)
  double reward = 0;                                        ///< this period's share of R_LC (Eq. 9)
  bool terminated = false;                                  ///< the episode ended merged
  bool truncated = false;  ///< the episode ended at the time limit (or a non-finite plant)
  Outcome outcome = Outcome::timeout;  ///< how the episode ended (when terminated or truncated)
};

/// Options of a DecisionEnvironment.
struct DecisionEnvironmentOptions {
  double decision_period = 0.5;  ///< seconds between decisions (infinite: one decision)
  double collision_weight = 2;   ///< c_c of R_LC (1 in curriculum 2, 2 in curriculum 3)
  double merge_reward = 100;     ///< R_max of R_LC
  LayoutKind layout = LayoutKind::augmented;  ///< how z is read
  EpisodeOptions episode;                     ///< per-episode options (its period is replaced)

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    validate_decision_period(decision_period);
    detail::require(std::isfinite(collision_weight) && collision_weight >= 0, "collision_weight",
                    collision_weight, "must be non-negative");
    detail::require(std::isfinite(merge_reward), "merge_reward", merge_reward, "must be finite");
  }
};

/// The closed loop of scenario type Sc and solver S as a sequence of decisions. The reward of
/// a step is `-c_c sum v_x^2` over its steps in contact, plus `R_max` on the step whose episode
/// ends merged, so that an episode's rewards add up to R_LC. An episode driven by a policy's
/// decisions is the episode run_episode gives with the same decisions (tested).
///
///     DecisionEnvironment<LaneChangeScenario, ActiveSetSolver<DynamicBicycle>> env(
///         LaneChangeSettings::curriculum(3), solver, {});
///     TimedObservation o = env.reset(seed);
///     for (DecisionStep s; !(s.terminated || s.truncated); o = s.observation)
///       s = env.step(policy.decide(o.head<10>(), o(10)));
template <Scenario Sc, Solver S>
class DecisionEnvironment {
 public:
  using Model = typename S::Model;  ///< the vehicle model

  /// An environment whose episodes use a copy of `solver`. Throws hlmpc::invalid_argument on
  /// bad options or scenario settings.
  DecisionEnvironment(typename Sc::Settings settings, const S& solver,
                      DecisionEnvironmentOptions options)
      : settings_(std::move(settings)),
        solver_(std::make_unique<S>(solver)),
        controller_(std::make_unique<MpcController<S>>(*solver_)),
        options_(options) {
    options_.validate();
    settings_.validate();
    options_.episode.decision_period = options_.decision_period;
  }

  /// Starts the episode of scenario seed `seed` (hlmpc-eval's trial i plays
  /// `trial_seed(seed, i)`); returns the first observation.
  TimedObservation reset(std::uint64_t seed) {
    stepper_.reset();
    scenario_ = std::make_unique<Sc>(settings_, seed);
    stepper_.emplace(*scenario_, *controller_, options_.episode);
    return timed(stepper_->observation(), stepper_->time());
  }

  /// Takes decision z now and runs the closed loop to the next decision or the end. Throws
  /// hlmpc::invalid_argument before reset, after the end, or for a z of the wrong size or with
  /// a non-finite entry.
  DecisionStep step(const Eigen::Ref<const Eigen::VectorXd>& z) {
    detail::require(stepper_.has_value(), "reset", 0, "step() needs a reset(seed) first");
    detail::require(!stepper_->done(), "step", stepper_->episode().steps,
                    "the episode has ended: reset(seed) starts the next one");
    const auto& settings = solver_->problem().settings();
    const double t = stepper_->time();
    stepper_->decide(options_.layout == LayoutKind::augmented
                         ? decision_tracking<AugmentedLayout, Model>(z, settings, t)
                         : decision_tracking<Se3Layout, Model>(z, settings, t));
    const double contact_before = stepper_->episode().collision_speed_sq;
    do {
      stepper_->step();
    } while (!stepper_->done() && !stepper_->decision_due());
    const Episode<Model>& ep = stepper_->episode();
    DecisionStep out;
    out.observation = timed(stepper_->observation(), stepper_->time());
    out.reward = -options_.collision_weight * (ep.collision_speed_sq - contact_before);
    if (stepper_->done()) {
      out.terminated = ep.merged;
      out.truncated = !ep.merged;
      out.outcome = ep.outcome;
      if (ep.merged) out.reward += options_.merge_reward;
    }
    return out;
  }

  /// The episode so far (its per-step record, outcome once ended); throws before reset.
  const Episode<Model>& episode() const {
    detail::require(stepper_.has_value(), "reset", 0, "no episode before reset(seed)");
    return stepper_->episode();
  }
  /// Its options.
  const DecisionEnvironmentOptions& options() const { return options_; }

 private:
  static TimedObservation timed(const Observation& o, double t) {
    TimedObservation x;
    x << o, t;
    return x;
  }

  typename Sc::Settings settings_;
  // Behind pointers: the controller refers to the solver and the stepper to both and to the
  // scenario, so the environment can move without breaking them.
  std::unique_ptr<S> solver_;
  std::unique_ptr<MpcController<S>> controller_;
  std::unique_ptr<Sc> scenario_;
  std::optional<EpisodeStepper<Sc, S>> stepper_;
  DecisionEnvironmentOptions options_;
};

}  // namespace hlmpc
