// hlmpc-stress: seeded random MPC instances, extreme but valid ones included, solved cold; and
// closed-loop episodes with random decision vectors. Checks that nothing crashes or throws, that
// every result carries a status, that usable results are finite, and that every applied input
// is finite and within the bounds. Prints the counts (and writes them with --json); exit 1 if a
// check failed.
#include <nlohmann/json.hpp>

#include <atomic>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <thread>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/core/parallel.hpp"
#include "hlmpc/core/random.hpp"
#include "hlmpc/io/atomic_file.hpp"
#include "programs/command_line.hpp"
#include "programs/mains.hpp"
#include "programs/options.hpp"

namespace programs::stress_program {

// The interior-point solver, which is also the active-set solver's cold start.
using StressedSolver = hlmpc::StructuredSolver<Car>;

// An instance of the lane-change family, stretched to extremes in a quarter of the draws each:
// v_x near 0, large headings, off-road starts, extreme and negative z entries, t_tra far outside
// the horizon.
hlmpc::MpcInstance<Car> random_instance(hlmpc::Random& r, const hlmpc::MpcSettings<Car>& s) {
  hlmpc::MpcInstance<Car> in;
  auto extreme = [&] { return r.uniform() < 0.25; };
  const double vx = extreme() ? r.uniform(0.0, 0.3) : r.uniform(0.0, 15.0);
  const double heading =
      extreme() ? r.uniform(-std::numbers::pi, std::numbers::pi) : r.normal(0.0, 0.1);
  const double py = extreme() ? r.uniform(-10.0, 10.0) : r.uniform(-3.0, 3.0);
  in.x0 << r.normal(30, 10), py, heading, vx, r.normal(0, extreme() ? 3.0 : 0.2),
      r.normal(0, extreme() ? 1.0 : 0.05);
  in.u_prev << r.uniform(s.input_lower(0), s.input_upper(0)),
      r.uniform(s.input_lower(1), s.input_upper(1));
  in.t = extreme() ? r.uniform(0, 100) : r.uniform(0, 15);
  in.x_goal << r.normal(60, 20), 2.5, 0, r.uniform(0, 8), 0, 0;
  Eigen::VectorXd z(13);
  const double w = extreme() ? 1000.0 : 5.0;
  z << in.x_goal(0) + r.normal(0, extreme() ? 500.0 : 10.0), r.normal(0, extreme() ? 50.0 : 2.0),
      r.normal(0, extreme() ? 5.0 : 0.3), r.normal(5, extreme() ? 50.0 : 3.0), r.normal(0, 1),
      r.normal(0, 1), r.uniform(-w, w), r.uniform(-w, w), r.uniform(-w, w), r.uniform(-w, w),
      r.uniform(-w, w), r.uniform(-w, w), extreme() ? r.uniform(-100, 200) : r.uniform(0, 6);
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, s);
  return in;
}

struct Counts {
  std::map<std::string, long> status;
  long violations = 0;  // a check failed
  std::vector<std::string> examples;
  std::mutex mutex;
  void add(const std::string& key) {
    std::lock_guard lock(mutex);
    ++status[key];
  }
  void violation(const std::string& what) {
    std::lock_guard lock(mutex);
    ++violations;
    if (examples.size() < 10) examples.push_back(what);
  }
};

}  // namespace programs::stress_program

int programs::stress_main(int argc, char** argv) {
  using namespace stress_program;
  programs::CommandLine cli{
      "Stress the MPC and the closed loop with random, extreme but valid inputs."};
  int instances = 10000, episodes = 1000, threads = 0, max_iterations = 200;
  std::uint64_t seed = 1;
  std::string json_path;
  cli.add("--instances", instances, "random MPC instances").range(0, 100000000).show_default();
  cli.add("--episodes", episodes, "closed-loop episodes with random z")
      .range(0, 10000000)
      .show_default();
  cli.add("--seed", seed, "seed").show_default();
  cli.add("--threads", threads, "threads (0: one per hardware thread)")
      .range(0, 1024)
      .show_default();
  cli.add("--max-iterations", max_iterations, "MPC iteration cap").range(1, 100000).show_default();
  cli.add("--json", json_path, "write the counts as JSON");
  cli.footer("Example: hlmpc-stress --instances 1000 --episodes 50 --json stress.json\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  if (threads == 0) threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  try {
    programs::prepare_output_file(json_path, "--json");
    const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
    const hlmpc::MpcProblem<Car> problem(
        Car{}, hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(settings));
    hlmpc::StructuredSolverSettings ss;
    ss.max_iterations = max_iterations;
    const StressedSolver prototype(problem, ss);
    const auto& ms = problem.settings();

    Counts solves;
    ProgressLine p1("instances", "instances");
    std::atomic<int> done{0};
    std::mutex progress_mutex;
    hlmpc::parallel_for(instances, threads, [&](int, std::size_t i) {
      thread_local std::unique_ptr<StressedSolver> solver;
      if (!solver) solver = std::make_unique<StressedSolver>(prototype);
      hlmpc::Random r(hlmpc::derive_seed(seed, static_cast<std::uint64_t>(i)));
      const auto in = random_instance(r, ms);
      try {
        const auto& res = solver->solve(in);
        solves.add(std::string(hlmpc::to_string(res.status)));
        if (res.status != hlmpc::Status::failed &&
            (!res.usable() || !res.x.allFinite() || !std::isfinite(res.kkt_residual))) {
          solves.violation("instance " + std::to_string(i) + ": " +
                           std::string(hlmpc::to_string(res.status)) + " but not finite");
        }
        if (res.status == hlmpc::Status::failed && res.message.empty()) {
          solves.violation("instance " + std::to_string(i) + ": failed without a message");
        }
      } catch (const std::exception& e) {
        solves.add("exception");
        solves.violation("instance " + std::to_string(i) + " threw: " + e.what());
      }
      std::lock_guard lock(progress_mutex);
      p1.update(++done, instances);
    });

    Counts steps;
    long applied = 0;
    std::map<std::string, long> outcomes;
    std::mutex outcome_mutex;
    ProgressLine p2("episodes", "episodes");
    done = 0;
    hlmpc::parallel_for(episodes, threads, [&](int, std::size_t i) {
      thread_local std::unique_ptr<StressedSolver> solver;
      thread_local std::unique_ptr<hlmpc::MpcController<StressedSolver>> controller;
      if (!solver) {
        solver = std::make_unique<StressedSolver>(prototype);
        controller = std::make_unique<hlmpc::MpcController<StressedSolver>>(*solver);
      }
      hlmpc::Random r(hlmpc::derive_seed(seed ^ 0xe915ull, static_cast<std::uint64_t>(i)));
      hlmpc::LaneChangeScenario sc(settings, hlmpc::derive_seed(seed, 1000000u + i));
      const auto o = hlmpc::observe(sc, sc.ego_start());
      Eigen::VectorXd z(13);
      z << o(4) + r.normal(0, 30), r.normal(0, 5), r.normal(0, 1), r.normal(5, 10), r.normal(0, 2),
          r.normal(0, 1), r.uniform(-50, 500), r.uniform(-50, 500), r.uniform(-50, 500),
          r.uniform(-50, 500), r.uniform(-50, 500), r.uniform(-50, 500), r.uniform(-20, 40);
      hlmpc::EpisodeOptions eo;
      eo.record = true;
      try {
        const auto ep =
            hlmpc::run_episode(sc, *controller, hlmpc::AugmentedLayout::tracking<Car>(z, ms), eo);
        for (const auto& rec : ep.log) {
          steps.add(std::string(hlmpc::to_string(rec.control.status)) + "/" +
                    std::string(hlmpc::to_string(rec.control.source)));
          const auto& u = rec.control.u;
          if (!u.allFinite() || (u.array() < ms.input_lower.array()).any() ||
              (u.array() > ms.input_upper.array()).any()) {
            steps.violation("episode " + std::to_string(i) + ": input out of bounds or not finite");
          }
        }
        std::lock_guard lock(outcome_mutex);
        applied += static_cast<long>(ep.log.size());
        ++outcomes[std::string(hlmpc::to_string(ep.outcome))];
      } catch (const std::exception& e) {
        steps.violation("episode " + std::to_string(i) + " threw: " + e.what());
      }
      std::lock_guard lock(progress_mutex);
      p2.update(++done, episodes);
    });

    nlohmann::json j;
    j["seed"] = seed;
    j["max_iterations"] = max_iterations;
    j["instances"] = instances;
    j["instance_status"] = solves.status;
    j["instance_violations"] = solves.violations;
    j["episodes"] = episodes;
    j["episode_outcomes"] = outcomes;
    j["steps"] = applied;
    j["step_status_source"] = steps.status;
    j["step_violations"] = steps.violations;
    std::vector<std::string> examples = solves.examples;
    examples.insert(examples.end(), steps.examples.begin(), steps.examples.end());
    j["violation_examples"] = examples;
    std::cout << j.dump(2) << "\n";
    if (!json_path.empty()) hlmpc::write_file_atomically(json_path, j.dump(2) + "\n");
    return solves.violations + steps.violations == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "hlmpc-stress: " << e.what() << "\n";
    return 2;
  }
}
