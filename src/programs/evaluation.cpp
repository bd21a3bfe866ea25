// hlmpc-eval's evaluation (evaluation.hpp): the request's checks, the dispatch to the
// (scenario, solver) pair, and the JSON summary.
#include "programs/evaluation.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

#include "programs/evaluation_pair.hpp"

namespace programs {

hlmpc::Evaluation run_evaluation(const EvaluationRequest& r) {
  if (r.trials < 1)
    throw std::invalid_argument("trials = " + std::to_string(r.trials) + ": must be >= 1");
  if (r.threads < 0)
    throw std::invalid_argument("threads = " + std::to_string(r.threads) + ": must be >= 0");
  if (r.ranks < 1 || r.rank < 0 || r.rank >= r.ranks) {
    throw std::invalid_argument("rank " + std::to_string(r.rank) + " of " +
                                std::to_string(r.ranks) + " ranks: not a rank of the world");
  }
  hlmpc::Evaluation result;
  with_scenario(r.common, [&](auto* tag, const auto& settings) {
    using Sc = std::remove_pointer_t<decltype(tag)>;
    result = r.common.solver == SolverKind::structured
                 ? evaluate_pair<Sc, hlmpc::StructuredSolver<Car>>(r, settings)
                 : evaluate_pair<Sc, hlmpc::ActiveSetSolver<Car>>(r, settings);
    return 0;
  });
  return result;
}

nlohmann::json evaluation_summary(const EvaluationRequest& r, const hlmpc::Evaluation& ev) {
  using hlmpc::Outcome;
  const auto ci = ev.ci95(Outcome::success);
  nlohmann::json j;
  j["method"] = display_name(r.common.method);
  j["scenario"] = hlmpc::name_of(r.common.scenario);
  j["sim"] = hlmpc::name_of(r.common.sim);
  j["solver"] = hlmpc::name_of(r.common.solver);
  if (r.common.sim == Simulator::sumo) j["road"] = hlmpc::name_of(r.common.road);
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
  j["mpc"] = std::string(hlmpc::to_string(actuation_for(r.common)));
  j["goal"] = hlmpc::name_of(goal_for(r.common));
  j["plant"] = hlmpc::name_of(plant_for(r.common));
  j["traffic"] = hlmpc::name_of(r.common.traffic);
  if (r.common.traffic == hlmpc::TrafficModel::reactive) {
    j["drivers"] = hlmpc::name_of(r.common.drivers);
  }
  // Comfort over every closed-loop step (docs/scenario.md): the bound-to-bound steering of the
  // paper's MPC shows here.
  j["comfort"] = {{"steering_rate_rad_s",
                   {{"p50", ev.steering_rate_quantile(0.5)},
                    {"p99", ev.steering_rate_quantile(0.99)},
                    {"max", ev.steering_rate_quantile(1.0)}}},
                  {"jerk_m_s3", {{"p50", ev.jerk_quantile(0.5)}, {"p99", ev.jerk_quantile(0.99)}}},
                  {"steering_reversals", ev.steering_reversals()},
                  {"steering_reversals_per_trial",
                   ev.trials.empty() ? 0.0 : double(ev.steering_reversals()) / ev.trials.size()}};
  // What the lane change cost the ego, from the car's motion (docs/scenario.md).
  j["ego"] = {{"lateral_acceleration_m_s2",
               {{"p50", ev.lateral_acceleration_quantile(0.5)},
                {"p99", ev.lateral_acceleration_quantile(0.99)},
                {"max", ev.lateral_acceleration_quantile(1.0)}}},
              {"deceleration_m_s2",
               {{"p99", ev.deceleration_quantile(0.99)}, {"max", ev.deceleration_quantile(1.0)}}},
              {"hard_braking_s_per_trial", ev.hard_braking_time_per_trial()},
              {"time_to_merge_s",
               {{"p50", ev.time_to_merge_quantile(0.5)}, {"p90", ev.time_to_merge_quantile(0.9)}}}};
  if (r.common.traffic == hlmpc::TrafficModel::reactive) {
    // What it cost the new follower (docs/traffic.md).
    std::vector<double> brakings = ev.new_follower_brakings();
    const std::size_t merges = brakings.size();
    j["new_follower"] = {{"trials", merges},
                         {"braking_m_s2_p99", hlmpc::quantile(brakings, 0.99)},
                         {"share_braking_above_2_m_s2", ev.new_follower_share_above(2.0)},
                         {"share_braking_above_4_m_s2", ev.new_follower_share_above(4.0)}};
  }
  j["steps"] = ev.steps();
  j["fallback_steps"] = ev.fallback_steps();
  j["max_iterations"] = r.common.max_iterations;
  j["wall_time_s"] = ev.wall_time;
  return j;
}

}  // namespace programs
