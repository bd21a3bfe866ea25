// hlmpc-eval: evaluates one method over N seeded closed-loop trials (success / collision /
// time-out, like the paper's Table I), in parallel threads; optional JSON summary and CSV per
// trial. Every method evaluated with the same --seed sees the same scenarios.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "hlmpc/io/atomic_file.hpp"
#include "program_support.hpp"

namespace {

using namespace programs;

struct EvalOptions {
  CommonOptions common;
  int trials = 100;
  std::uint64_t seed = 1;
  int threads = 0;
  std::string json_path;
  std::string csv_dir;
  std::string plot_dir;
  std::optional<double> flow_speed_std;
};

nlohmann::json summary(const EvalOptions& o, const hlmpc::Evaluation& ev) {
  using hlmpc::Outcome;
  const auto ci = ev.ci95(Outcome::success);
  nlohmann::json j;
  j["method"] = display_name(o.common.method);
  j["scenario"] = o.common.scenario;
  j["sim"] = o.common.sim;
  j["solver"] = o.common.solver;
  if (o.common.sim == "sumo") j["road"] = o.common.road;
  j["curriculum"] = o.common.curriculum;
  if (o.flow_speed_std) j["flow_speed_std"] = *o.flow_speed_std;
  j["trials"] = ev.trials.size();
  j["seed"] = o.seed;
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
  j["max_iterations"] = o.common.max_iterations;
  j["wall_time_s"] = ev.wall_time;
  return j;
}

std::string trials_csv(const hlmpc::Evaluation& ev) {
  std::ostringstream out;
  out << "trial,seed,outcome,duration_s,steps,fallback_steps,collision_steps,first_contact,"
         "first_contact_time_s,converged_steps,solve_ms_p50,solve_ms_max";
  const int nz = ev.trials.empty() ? 0 : static_cast<int>(ev.trials.front().z.size());
  for (int i = 0; i < nz; ++i) out << ",z" << i;
  out << "\n";
  for (const auto& t : ev.trials) {
    std::vector<double> times = t.solve_times;
    const double p50 = hlmpc::quantile(times, 0.5), mx = hlmpc::quantile(times, 1.0);
    out << t.trial << "," << t.seed << "," << hlmpc::to_string(t.outcome) << "," << cell(t.duration)
        << "," << t.steps << "," << t.fallback_steps << "," << t.collision_steps << ","
        << hlmpc::to_string(t.first_contact) << "," << cell(t.first_contact_time) << ","
        << t.converged_steps << "," << cell(1e3 * p50) << "," << cell(1e3 * mx);
    for (int i = 0; i < t.z.size(); ++i) out << "," << cell(t.z(i));
    out << "\n";
  }
  return out.str();
}

// Every closed-loop solve time of the evaluation, in ms, for the solve-time plot.
std::string solve_times_csv(const hlmpc::Evaluation& ev) {
  std::string out = "solve_ms\n";
  for (const auto& t : ev.trials) {
    for (double s : t.solve_times) out += cell(1e3 * s) + "\n";
  }
  return out;
}

void print_table(const EvalOptions& o, const hlmpc::Evaluation& ev) {
  using hlmpc::Outcome;
  const auto ci = ev.ci95(Outcome::success);
  std::printf("%-12s %6s %8s %14s %9s %8s %9s %22s %8s\n", "method", "trials", "success",
              "success 95% CI", "collision", "time-out", "mean time", "solve ms p50/p99/max",
              "fallback");
  std::printf(
      "%-12s %6zu %7.1f%% %6.1f-%5.1f%% %8.1f%% %7.1f%% %7.2f s %7.2f/%6.2f/%7.2f %8ld\n",
      display_name(o.common.method).c_str(), ev.trials.size(), 100 * ev.rate(Outcome::success),
      100 * ci(0), 100 * ci(1), 100 * ev.rate(Outcome::collision), 100 * ev.rate(Outcome::timeout),
      ev.mean_episode_time(), 1e3 * ev.solve_time_quantile(0.5), 1e3 * ev.solve_time_quantile(0.99),
      1e3 * ev.solve_time_quantile(1.0), ev.fallback_steps());
  const std::string sim =
      o.common.sim == "sumo" ? " in SUMO (" + o.common.road + " road)" : std::string();
  std::printf("scenario %s%s, curriculum %d, seed %llu; %ld steps in %.2f s wall\n",
              o.common.scenario.c_str(), sim.c_str(), o.common.curriculum,
              static_cast<unsigned long long>(o.seed), ev.steps(), ev.wall_time);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Evaluate a method over seeded closed-loop lane-change trials."};
  EvalOptions o;
  add_common_options(app, o.common);
  add_solver_option(app, o.common);
  app.add_option("--trials", o.trials, "number of trials")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "evaluation seed (trial i plays scenario trial_seed(seed, i))")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "worker threads (0: one per hardware thread)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--json", o.json_path, "write the summary as JSON to this file");
  app.add_option("--csv", o.csv_dir, "write DIR/trials.csv (one row per trial)");
  app.add_option("--plot", o.plot_dir,
                 "write DIR/summary.json, DIR/solve_ms.csv and their plots DIR/outcomes.png and "
                 "DIR/solve_times.png (needs Python with matplotlib)");
  app.add_option_function<double>(
         "--flow-speed-std", [&o](double v) { o.flow_speed_std = v; },
         "paper scenario: the flow's (and the gap's) speed std instead of the curriculum's (a "
         "diagnostic: how much of the failures the gap's speed changes cause)")
      ->check(CLI::NonNegativeNumber);
  app.footer(
      "Example: hlmpc-eval --method mpc-crl --trials 100 --seed 2026 --json crl.json --plot "
      "plots/crl\n");
  CLI11_PARSE(app, argc, argv);
  try {
    prepare_output_file(o.json_path, "--json");
    prepare_output_directory(o.csv_dir, "--csv");
    prepare_output_directory(o.plot_dir, "--plot");
    return with_scenario(o.common, [&](auto* tag, const auto& curriculum_settings) {
      using Sc = std::remove_pointer_t<decltype(tag)>;
      auto settings = curriculum_settings;
      if (o.flow_speed_std) {
        if constexpr (requires { settings.flow_speed_std; }) {
          settings.flow_speed_std = *o.flow_speed_std;
        } else {
          throw std::invalid_argument("--flow-speed-std applies to the paper scenario only");
        }
      }
      const hlmpc::MpcProblem<Car> problem(Car{}, hlmpc::mpc_settings_for<Sc, Car>(settings));
      hlmpc::EvaluationOptions eo;
      eo.trials = o.trials;
      eo.seed = o.seed;
      eo.threads = threads_for(o.common.sim, o.threads);
      ProgressLine progress("trials", "trials");
      eo.progress = [&](int done, int total) { progress.update(done, total); };
      const hlmpc::Evaluation ev = with_solver(o.common, problem, [&](const auto& solver) {
        return with_decision_source(o.common, problem.settings(), [&](const auto& decisions) {
          return hlmpc::evaluate<Sc>(settings, solver, decisions, eo);
        });
      });
      print_table(o, ev);
      if (!o.json_path.empty()) {
        hlmpc::write_file_atomically(o.json_path, summary(o, ev).dump(2) + "\n");
      }
      if (!o.csv_dir.empty()) {
        hlmpc::write_file_atomically(std::filesystem::path(o.csv_dir) / "trials.csv",
                                     trials_csv(ev));
      }
      if (!o.plot_dir.empty()) {
        const std::filesystem::path dir(o.plot_dir);
        hlmpc::write_file_atomically(dir / "summary.json", summary(o, ev).dump(2) + "\n");
        hlmpc::write_file_atomically(dir / "solve_ms.csv", solve_times_csv(ev));
        if (!run_plot_script("plot_eval.py", {o.plot_dir})) return 3;
      }
      return 0;
    });
  } catch (const std::exception& e) {
    std::cerr << "hlmpc-eval: " << e.what() << "\n";
    return 2;
  }
}
