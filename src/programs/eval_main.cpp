// hlmpc-eval: evaluates one method over N seeded closed-loop trials (success / collision /
// time-out, like the paper's Table I), in parallel threads; optional JSON summary and CSV per
// trial. Every method evaluated with the same --seed sees the same scenarios.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "hlmpc/io/atomic_file.hpp"
#include "programs/command_line.hpp"
#include "programs/evaluation.hpp"
#include "programs/mains.hpp"
#include "programs/mpi_world.hpp"
#if HLMPC_HAVE_MPI
#include "hlmpc/distributed/evaluation.hpp"
#endif

namespace programs::eval_program {

struct EvalOptions {
  EvaluationRequest request;
  std::string json_path;
  std::string csv_dir;
  std::string plot_dir;
};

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
      display_name(o.request.common.method).c_str(), ev.trials.size(),
      100 * ev.rate(Outcome::success), 100 * ci(0), 100 * ci(1), 100 * ev.rate(Outcome::collision),
      100 * ev.rate(Outcome::timeout), ev.mean_episode_time(), 1e3 * ev.solve_time_quantile(0.5),
      1e3 * ev.solve_time_quantile(0.99), 1e3 * ev.solve_time_quantile(1.0), ev.fallback_steps());
  const std::string sim =
      o.request.common.sim == Simulator::sumo
          ? " in SUMO (" + std::string(hlmpc::name_of(o.request.common.road)) + " road)"
          : std::string();
  const std::string traffic =
      o.request.common.traffic == hlmpc::TrafficModel::reactive
          ? "reactive (" + std::string(hlmpc::name_of(o.request.common.drivers)) + ")"
          : "paper";
  std::printf(
      "scenario %s%s, curriculum %d, seed %llu, mpc %s, %s goal, %s plant, %s traffic; %ld steps "
      "in %.2f s wall\n",
      hlmpc::name_of(o.request.common.scenario).data(), sim.c_str(), o.request.common.curriculum,
      static_cast<unsigned long long>(o.request.seed),
      std::string(hlmpc::to_string(actuation_for(o.request.common))).c_str(),
      hlmpc::name_of(goal_for(o.request.common)).data(),
      hlmpc::name_of(plant_for(o.request.common)).data(), traffic.c_str(), ev.steps(),
      ev.wall_time);
  std::printf(
      "comfort: steering rate p50/p99/max %.2f/%.2f/%.2f rad/s, jerk p99 %.1f m/s^3, %ld "
      "bound-to-bound steering reversals (%.2f per trial)\n",
      ev.steering_rate_quantile(0.5), ev.steering_rate_quantile(0.99),
      ev.steering_rate_quantile(1.0), ev.jerk_quantile(0.99), ev.steering_reversals(),
      ev.trials.empty() ? 0.0 : double(ev.steering_reversals()) / ev.trials.size());
  std::printf(
      "ego: lateral acceleration p50/p99/max %.2f/%.2f/%.2f m/s^2, deceleration p99 %.2f m/s^2, "
      "%.2f s per trial braking harder than %.0f m/s^2, time to merge p50/p90 %.2f/%.2f s\n",
      ev.lateral_acceleration_quantile(0.5), ev.lateral_acceleration_quantile(0.99),
      ev.lateral_acceleration_quantile(1.0), ev.deceleration_quantile(0.99),
      ev.hard_braking_time_per_trial(), hlmpc::hard_braking, ev.time_to_merge_quantile(0.5),
      ev.time_to_merge_quantile(0.9));
  if (o.request.common.traffic == hlmpc::TrafficModel::reactive) {
    std::vector<double> brakings = ev.new_follower_brakings();
    std::printf(
        "new follower (%zu trials): braking p99 %.2f m/s^2, harder than 2 m/s^2 in %.1f %%, "
        "than 4 m/s^2 in %.1f %%\n",
        brakings.size(), hlmpc::quantile(brakings, 0.99), 100 * ev.new_follower_share_above(2.0),
        100 * ev.new_follower_share_above(4.0));
  }
}

}  // namespace programs::eval_program

int programs::eval_main(int argc, char** argv) {
  using namespace eval_program;
  programs::CommandLine cli{"Evaluate a method over seeded closed-loop lane-change trials."};
  EvalOptions o;
  add_common_options(cli, o.request.common);
  add_solver_option(cli, o.request.common);
  add_decision_period_option(cli, o.request.common);
  cli.add("--trials", o.request.trials, "number of trials").range(1, 10000000).show_default();
  cli.add("--seed", o.request.seed, "evaluation seed (trial i plays scenario trial_seed(seed, i))")
      .show_default();
  cli.add("--threads", o.request.threads, "worker threads (0: one per hardware thread)")
      .range(0, 1024)
      .show_default();
  cli.add("--json", o.json_path, "write the summary as JSON to this file");
  cli.add("--csv", o.csv_dir, "write DIR/trials.csv (one row per trial)");
  cli.add("--plot", o.plot_dir,
          "write DIR/summary.json, DIR/solve_ms.csv and their plots DIR/outcomes.png and "
          "DIR/solve_times.png (needs Python with matplotlib)");
  cli.add_function<double>(
         "--flow-speed-std", [&o](double v) { o.request.flow_speed_std = v; },
         "paper scenario: the flow's (and the gap's) speed std instead of the curriculum's (a "
         "diagnostic: how much of the failures the gap's speed changes cause)")
      .non_negative();
  cli.footer(
      "Example: hlmpc-eval --method mpc-crl --trials 100 --seed 2026 --json crl.json --plot "
      "plots/crl\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  std::unique_ptr<World> world;
  try {
    world = start_world(argc, argv);
    if (world) {  // this rank runs its block of the trials; rank 0 gathers them
      o.request.rank = world->rank();
      o.request.ranks = world->size();
    }
    const bool root = !world || world->root();
    prepare_output_file(o.json_path, "--json");
    prepare_output_directory(o.csv_dir, "--csv");
    prepare_output_directory(o.plot_dir, "--plot");
    ProgressLine progress(world && world->size() > 1 ? "rank 0's trials" : "trials", "trials");
    if (root) o.request.progress = [&](int done, int total) { progress.update(done, total); };
    const auto t0 = std::chrono::steady_clock::now();
    hlmpc::Evaluation ev = run_evaluation(o.request);
#if HLMPC_HAVE_MPI
    if (world && world->size() > 1) {
      ev = hlmpc::distributed::gather_evaluation(*world, std::move(ev), t0);
    }
#endif
    if (!root) return 0;  // rank 0 reports and writes
    print_table(o, ev);
    const std::string summary = evaluation_summary(o.request, ev).dump(2) + "\n";
    if (!o.json_path.empty()) hlmpc::write_file_atomically(o.json_path, summary);
    if (!o.csv_dir.empty()) {
      hlmpc::write_file_atomically(std::filesystem::path(o.csv_dir) / "trials.csv", trials_csv(ev));
    }
    if (!o.plot_dir.empty()) {
      const std::filesystem::path dir(o.plot_dir);
      hlmpc::write_file_atomically(dir / "summary.json", summary);
      hlmpc::write_file_atomically(dir / "solve_ms.csv", solve_times_csv(ev));
      if (!run_plot_script("plot_eval.py", {o.plot_dir})) return 3;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "hlmpc-eval: " << e.what() << "\n";
    end_world_after_error(world.get(), 2);
    return 2;
  }
}
