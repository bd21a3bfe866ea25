// One evaluation as hlmpc-eval runs it, shared by hlmpc-eval and the Python module
// (hlmpc.evaluate), so that both give the same numbers and the same summary keys.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>

#include "hlmpc/closed_loop/evaluation.hpp"
#include "programs/mpi_world.hpp"
#include "programs/options.hpp"
#if HLMPC_HAVE_MPI
#include "hlmpc/distributed/evaluation.hpp"
#endif

namespace programs {

/// What to evaluate: the method and its world, the trials and their seed.
struct EvaluationRequest {
  CommonOptions common;
  int trials = 100;
  std::uint64_t seed = 1;
  int threads = 0;
  std::optional<double> flow_speed_std;    ///< paper scenario: replaces the flow speed's std
  std::function<void(int, int)> progress;  ///< (done, total), from the workers; may be empty
  /// The MPI world to spread the trials over (null: this process runs them all). The whole
  /// evaluation comes back on rank 0 only.
  const World* world = nullptr;
};

/// Runs the evaluation. Throws std::invalid_argument for a request that cannot run.
inline hlmpc::Evaluation run_evaluation(const EvaluationRequest& r) {
  if (r.trials < 1)
    throw std::invalid_argument("trials = " + std::to_string(r.trials) + ": must be >= 1");
  if (r.threads < 0)
    throw std::invalid_argument("threads = " + std::to_string(r.threads) + ": must be >= 0");
  hlmpc::Evaluation result;
  with_scenario(r.common, [&](auto* tag, const auto& curriculum_settings) {
    using Sc = std::remove_pointer_t<decltype(tag)>;
    auto settings = curriculum_settings;
    if (r.flow_speed_std) {
      if constexpr (requires { settings.flow_speed_std; }) {
        settings.flow_speed_std = *r.flow_speed_std;
      } else {
        throw std::invalid_argument("--flow-speed-std applies to the paper scenario only");
      }
    }
    const hlmpc::MpcProblem<Car> problem(Car{}, hlmpc::mpc_settings_for<Sc, Car>(settings));
    hlmpc::EvaluationOptions eo;
    eo.trials = r.trials;
    eo.seed = r.seed;
    eo.threads = threads_for(r.common.sim, r.threads);
    if (r.progress) eo.progress = r.progress;
    result = with_solver(r.common, problem, [&](const auto& solver) {
      return with_decision_source(r.common, problem.settings(), [&](const auto& decisions) {
        hlmpc::EvaluationOptions eo_with_period = eo;
        eo_with_period.episode.decision_period = decision_period_for(r.common, decisions);
        const hlmpc::EvaluationOptions& eo = eo_with_period;
#if HLMPC_HAVE_MPI
        if (r.world && r.world->size() > 1) {
          return hlmpc::distributed::evaluate<Sc>(*r.world, settings, solver, decisions, eo);
        }
#endif
        return hlmpc::evaluate<Sc>(settings, solver, decisions, eo);
      });
    });
    return 0;
  });
  return result;
}

/// The summary of hlmpc-eval --json (keys: docs/scenario.md).
inline nlohmann::json evaluation_summary(const EvaluationRequest& r, const hlmpc::Evaluation& ev) {
  using hlmpc::Outcome;
  const auto ci = ev.ci95(Outcome::success);
  nlohmann::json j;
  j["method"] = display_name(r.common.method);
  j["scenario"] = r.common.scenario;
  j["sim"] = r.common.sim;
  j["solver"] = r.common.solver;
  if (r.common.sim == "sumo") j["road"] = r.common.road;
  j["curriculum"] = r.common.curriculum;
  const double period = ev.trials.empty() ? hlmpc::decide_once : ev.decision_period;
  j["decision_period"] = std::isfinite(period) ? nlohmann::json(period) : nlohmann::json("once");
  long decisions = 0;
  for (const auto& t : ev.trials) decisions += t.decisions;
  j["decisions_per_episode"] = ev.trials.empty() ? 0.0 : double(decisions) / ev.trials.size();
  if (r.flow_speed_std) j["flow_speed_std"] = *r.flow_speed_std;
  j["trials"] = ev.trials.size();
  j["seed"] = r.seed;
  j["success"] = ev.rate(Outcome::success);
  j["collision"] = ev.rate(Outcome::collision);
  j["timeout"] = ev.rate(Outcome::timeout);
  j["success_ci95"] = {ci(0), ci(1)};
  const auto cc = ev.ci95(Outcome::collision);
  j["collision_ci95"] = {cc(0), cc(1)};
  j["mean_episode_time_s"] = ev.mean_episode_time();
  j["mpc_solve_ms"] = {{"p50", 1e3 * ev.solve_time_quantile(0.5)},
                       {"p99", 1e3 * ev.solve_time_quantile(0.99)},
                       {"max", 1e3 * ev.solve_time_quantile(1.0)}};
  j["steps"] = ev.steps();
  j["fallback_steps"] = ev.fallback_steps();
  j["max_iterations"] = r.common.max_iterations;
  j["wall_time_s"] = ev.wall_time;
  return j;
}

}  // namespace programs
