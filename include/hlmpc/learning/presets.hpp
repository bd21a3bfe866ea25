/// @file
/// Learner presets: everything that defines a training run besides the method and the seed (the
/// update's estimator, the optimiser, the output map, the stage lengths). `paper` is spec §5
/// exactly; `hlmpc` is the stronger default measured in docs/experiments/results-log.md.
#pragma once

#include <string>
#include <vector>

#include "hlmpc/learning/adam.hpp"
#include "hlmpc/learning/policy.hpp"
#include "hlmpc/learning/trainer.hpp"

namespace hlmpc {

/// A learner preset.
struct LearnerPreset {
  std::string name;                  ///< "paper" or "hlmpc"
  TrainerOptions trainer;            ///< the update
  AdamSettings adam;                 ///< the optimiser
  bool relative_output_map = false;  ///< OutputMap::relative instead of OutputMap::paper
  std::vector<int> crl_updates;      ///< C1, C2, C3 updates of the curriculum methods
  int rl_updates = 0;                ///< C3 updates of MPC-RL
  /// How often the policy decides (DecisionSchedule::once: the paper's once per episode).
  DecisionSchedule schedule = DecisionSchedule::once();
  /// A re-deciding relative map's `v_x,ref` from the gap's speed at the decision, not absolute
  /// (OutputMap::reactive's `speed_from_gap`).
  bool speed_from_gap = false;

  /// The output map of a layout under this preset; `lane_y` is the ego lane's centre, the
  /// origin of a re-deciding relative map's p_y (OutputMap::reactive).
  OutputMap output_map(LayoutKind k, double lane_y = 0.0) const {
    if (!relative_output_map) return OutputMap::paper(k);
    return schedule.redecides() ? OutputMap::reactive(k, lane_y, speed_from_gap)
                                : OutputMap::relative(k);
  }

  /// Spec §5 exactly: one scenario and 13 one-sided perturbations eps_j ~ N(0, 1) of z per
  /// update, 100 / 100 / 100 updates (300 for MPC-RL), Adam 3e-4 x 0.96 every 32 updates, the
  /// affine output map.
  static LearnerPreset paper() {
    return {"paper", TrainerOptions::paper(), AdamSettings{}, false, {100, 100, 100},
            300,     DecisionSchedule::once()};
  }

  /// hlmpc's default (docs/learning.md): TrainerOptions::hlmpc_default() with the moving goal
  /// (EpisodeOptions::moving_goal, docs/mpc.md), Adam 1e-3 x 0.96 every 10 updates, the
  /// relative output map, 20 / 60 / 120 updates (200 for MPC-RL), one decision per episode.
  /// `schedule = DecisionSchedule::every(1.0)` (`hlmpc-train --decision-period 1`) re-decides
  /// every second; it did not beat deciding once over three training seeds
  /// (docs/experiments/results-log.md), so it is not the default.
  static LearnerPreset hlmpc_default() {
    AdamSettings adam;
    adam.learning_rate = 1e-3;
    adam.decay_every = 10;
    TrainerOptions trainer = TrainerOptions::hlmpc_default();
    trainer.episode.moving_goal = true;
    return {"hlmpc", trainer, adam, true, {20, 60, 120}, 200, DecisionSchedule::once()};
  }

  /// The preset called `name` ("paper" or "hlmpc"); throws hlmpc::invalid_argument otherwise.
  static LearnerPreset named(const std::string& name) {
    if (name == "paper") return paper();
    if (name == "hlmpc" || name == "default") return hlmpc_default();
    throw invalid_argument("preset \"" + name + "\" is not known (paper or hlmpc)");
  }
};

}  // namespace hlmpc
