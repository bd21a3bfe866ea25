// hlmpc-search: for each scenario of an evaluation set, searches a decision vector z whose
// closed-loop episode succeeds (cross-entropy method, hlmpc/learning/decision_search.hpp), and
// reports per trial and in total whether one was found and after how many episodes. The
// diagnostic for "is it my policy or my MPC?": a scenario the search solves and the policy does
// not is the policy's failure.
#include <nlohmann/json.hpp>

#include <iostream>

#include "hlmpc/io/atomic_file.hpp"
#include "hlmpc/learning/decision_search.hpp"
#include "programs/command_line.hpp"
#include "programs/mains.hpp"
#include "programs/options.hpp"

namespace programs::search_program {

struct SearchOptions {
  CommonOptions common;
  int trials = 100;
  std::uint64_t seed = 1;
  int threads = 0;
  hlmpc::DecisionSearchOptions search;
  std::string json_path;
};

nlohmann::json summary(const SearchOptions& o, const std::vector<hlmpc::DecisionSearchResult>& r,
                       double wall) {
  int found = 0;
  long episodes = 0, episodes_found = 0;
  nlohmann::json per_trial = nlohmann::json::array();
  for (std::size_t i = 0; i < r.size(); ++i) {
    found += r[i].found;
    episodes += r[i].episodes;
    if (r[i].found) episodes_found += r[i].episodes;
    nlohmann::json z = nlohmann::json::array();
    for (Eigen::Index j = 0; j < r[i].z.size(); ++j) z.push_back(r[i].z(j));
    per_trial.push_back({{"trial", i},
                         {"seed", hlmpc::trial_seed(o.seed, static_cast<int>(i))},
                         {"found", r[i].found},
                         {"episodes", r[i].episodes},
                         {"outcome", hlmpc::to_string(r[i].best_outcome)},
                         {"reward", r[i].best_reward},
                         {"z", z}});
  }
  const double n = std::max<std::size_t>(r.size(), 1);
  return {
      {"scenario", hlmpc::name_of(o.common.scenario)},
      {"sim", hlmpc::name_of(o.common.sim)},
      {"curriculum", o.common.curriculum},
      {"solver", hlmpc::name_of(o.common.solver)},
      {"trials", r.size()},
      {"seed", o.seed},
      {"budget", o.search.budget},
      {"population", o.search.population},
      {"found", found / n},
      {"found_count", found},
      {"mean_episodes", episodes / n},
      {"mean_episodes_when_found",
       found > 0 ? nlohmann::json(static_cast<double>(episodes_found) / found) : nlohmann::json()},
      {"episodes", episodes},
      {"wall_time_s", wall},
      {"per_trial", per_trial}};
}

}  // namespace programs::search_program

int programs::search_main(int argc, char** argv) {
  using namespace search_program;
  programs::CommandLine cli{
      "Search, for each scenario of an evaluation set, a decision z whose episode succeeds."};
  SearchOptions o;
  cli.add("--trials", o.trials, "number of scenarios (those of hlmpc-eval --seed S)")
      .range(1, 10000000)
      .show_default();
  cli.add("--seed", o.seed, "evaluation seed (trial i plays scenario trial_seed(seed, i))")
      .show_default();
  add_scenario_option(cli, o.common);
  add_simulator_options(cli, o.common);
  add_curriculum_and_iteration_options(cli, o.common);
  add_solver_option(cli, o.common);
  add_mpc_option(cli, o.common);
  cli.add("--budget", o.search.budget, "episodes per scenario at most")
      .range(1, 1000000)
      .show_default();
  cli.add("--population", o.search.population, "episodes per generation")
      .range(2, 100000)
      .show_default();
  cli.add("--threads", o.threads, "worker threads (0: one per hardware thread)")
      .range(0, 1024)
      .show_default();
  cli.add("--json", o.json_path, "write the summary and the per-trial results as JSON");
  cli.footer("Example: hlmpc-search --trials 100 --seed 2026 --json search.json\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  try {
    prepare_output_file(o.json_path, "--json");
    return with_scenario(o.common, [&](auto* tag, const auto& settings) {
      using Sc = std::remove_pointer_t<decltype(tag)>;
      const hlmpc::MpcProblem<Car> problem(Car{}, mpc_settings_for<Sc>(o.common, settings));
      ProgressLine progress("scenarios", "scenarios");
      const auto t0 = std::chrono::steady_clock::now();
      hlmpc::EpisodeOptions episode;
      episode.moving_goal = o.common.goal.value_or(default_goal) == Goal::moving;
      episode.plant = hlmpc::PlantSettings::of(o.common.plant.value_or(default_plant));
      episode.predict_dead_time = true;
      const auto results = with_solver(o.common, problem, [&](const auto& solver) {
        return hlmpc::search_decisions<hlmpc::AugmentedLayout, Sc>(
            settings, solver, hlmpc::OutputMap::relative(hlmpc::LayoutKind::augmented), o.search,
            o.trials, o.seed, threads_for(o.common.sim, o.threads),
            [&](int done, int total) { progress.update(done, total); }, episode);
      });
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const nlohmann::json j = summary(o, results, wall);
      std::printf(
          "found a successful z for %d of %zu scenarios (%.1f %%), %.1f episodes per "
          "scenario on average, budget %d; %.1f s wall\n",
          j["found_count"].get<int>(), results.size(), 100 * j["found"].get<double>(),
          j["mean_episodes"].get<double>(), o.search.budget, wall);
      if (!o.json_path.empty()) hlmpc::write_file_atomically(o.json_path, j.dump(2) + "\n");
      return 0;
    });
  } catch (const std::exception& e) {
    std::cerr << "hlmpc-search: " << e.what() << "\n";
    return 2;
  }
}
