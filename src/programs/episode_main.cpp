// hlmpc-episode: runs one closed-loop episode and writes it as CSV for the plotting script
// (scripts/plot_episode.py): DIR/episode.csv (one row per step), DIR/plan.csv (the planned
// trajectory of every step), DIR/traffic.csv (every obstacle at every step), DIR/scene.json.
// The scenario is trial --trial of an evaluation seeded with --seed, so that any trial of
// hlmpc-eval can be replayed.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/closed_loop/evaluation.hpp"  // trial_seed: the scenarios of hlmpc-eval
#include "hlmpc/io/atomic_file.hpp"
#include "programs/command_line.hpp"
#include "programs/mains.hpp"
#include "programs/options.hpp"

namespace programs::episode_program {

std::string obstacle_kind(hlmpc::Obstacle::Kind k) {
  switch (k) {
    case hlmpc::Obstacle::Kind::flow:
      return "flow";
    case hlmpc::Obstacle::Kind::front:
      return "front";
    case hlmpc::Obstacle::Kind::dead_end:
      return "dead_end";
  }
  return "?";
}

struct Tables {
  std::string episode, plan, traffic;
};

Tables tables(const hlmpc::Episode<Car>& ep) {
  std::ostringstream e, p, t;
  e << "step,t,px,py,phi,vx,vy,omega,a,delta,source,status,iterations,solve_ms,contact,chance_x,"
       "chance_vx\n";
  p << "step,k,px,py,phi,vx\n";
  t << "step,t,id,kind,x,y,heading,length,width,speed\n";
  for (std::size_t s = 0; s < ep.log.size(); ++s) {
    const auto& r = ep.log[s];
    e << s << "," << cell(r.time);
    for (int i = 0; i < Car::nx; ++i) e << "," << cell(r.x(i));
    e << "," << cell(r.control.u(0)) << "," << cell(r.control.u(1)) << ","
      << hlmpc::to_string(r.control.source) << "," << hlmpc::to_string(r.control.status) << ","
      << r.control.iterations << "," << cell(1e3 * r.control.solve_time) << ","
      << hlmpc::to_string(r.contact) << "," << cell(r.chance.x) << "," << cell(r.chance.speed)
      << "\n";
    for (int k = 0; k < r.plan.cols(); ++k) {
      p << s << "," << k << "," << cell(r.plan(0, k)) << "," << cell(r.plan(1, k)) << ","
        << cell(r.plan(2, k)) << "," << cell(r.plan(3, k)) << "\n";
    }
    for (std::size_t id = 0; id < r.traffic.size(); ++id) {
      const auto& o = r.traffic[id];
      t << s << "," << cell(r.time) << "," << id << "," << obstacle_kind(o.kind) << ","
        << cell(o.body.x) << "," << cell(o.body.y) << "," << cell(o.body.heading) << ","
        << cell(o.body.length) << "," << cell(o.body.width) << "," << cell(o.speed) << "\n";
    }
  }
  // The final state, after the last input, closes the executed trajectory.
  e << ep.log.size() << "," << cell(ep.duration);
  for (int i = 0; i < Car::nx; ++i) e << "," << cell(ep.final_state(i));
  e << ",,,end,,,,,,\n";
  return {e.str(), p.str(), t.str()};
}

}  // namespace programs::episode_program

int programs::episode_main(int argc, char** argv) {
  using namespace episode_program;
  programs::CommandLine cli{
      "Run one closed-loop lane-change episode and write it as CSV for plotting."};
  CommonOptions o;
  std::uint64_t seed = 1;
  int trial = 0;
  std::string out;
  add_common_options(cli, o);
  add_solver_option(cli, o);
  add_decision_period_option(cli, o);
  cli.add("--seed", seed, "evaluation seed (as in hlmpc-eval)").show_default();
  cli.add("--trial", trial, "trial index of that evaluation").non_negative().show_default();
  cli.add("--out", out, "output directory (created)").required();
  bool plot = false;
  cli.add_flag("--plot", plot,
               "also draw DIR/keyframes.png and DIR/profiles.png (needs Python with matplotlib)");
  cli.footer(
      "Example: hlmpc-episode --method mpc-crl --seed 2026 --trial 0 --out episode --plot\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  try {
    prepare_output_directory(out, "--out");
    return with_scenario(o, [&](auto* tag, const auto& settings) {
      using Sc = std::remove_pointer_t<decltype(tag)>;
      const hlmpc::MpcProblem<Car> problem(Car{}, mpc_settings_for<Sc>(o, settings));
      Sc scenario(settings, hlmpc::trial_seed(seed, trial));
      Eigen::VectorXd z;
      std::vector<std::pair<double, Eigen::VectorXd>> decisions;  // (time, z) of each decision
      hlmpc::EpisodeOptions eo;
      eo.record = true;
      set_world(o, eo);
      const hlmpc::Episode<Car> ep = with_solver(o, problem, [&](auto& solver) {
        hlmpc::MpcController<std::decay_t<decltype(solver)>> controller(solver);
        return with_decision_source(o, problem.settings(), [&](const auto& d) {
          using Layout = typename std::decay_t<decltype(d)>::Layout;
          eo.decision_period = decision_period_for(o, d);
          auto decide = [&](const hlmpc::Observation& obs, double t) {
            const Eigen::VectorXd zt = hlmpc::decide_at(d, obs, t);
            if (t == 0.0) z = zt;
            decisions.push_back({t, zt});
            return hlmpc::decision_tracking<Layout, Car>(zt, problem.settings(), t);
          };
          return hlmpc::run_episode(scenario, controller, decide, eo);
        });
      });

      const std::filesystem::path dir(out);
      const Tables t = tables(ep);
      hlmpc::write_file_atomically(dir / "episode.csv", t.episode);
      hlmpc::write_file_atomically(dir / "plan.csv", t.plan);
      hlmpc::write_file_atomically(dir / "traffic.csv", t.traffic);
      nlohmann::json scene;
      scene["method"] = display_name(o.method);
      scene["scenario"] = hlmpc::name_of(o.scenario);
      scene["sim"] = hlmpc::name_of(o.sim);
      scene["solver"] = hlmpc::name_of(o.solver);
      if (o.sim == Simulator::sumo) scene["road"] = hlmpc::name_of(o.road);
      if constexpr (requires { scenario.shift(); }) {
        // The road's centreline (from the world origin along +x; a ring turns left), and where
        // the scenario's frame sits on it: for plots in the world frame.
        const auto& net = scenario.settings().network;
        scene["centreline"] = {{"shape", std::string(hlmpc::to_string(net.road))},
                               {"radius", net.ring_radius},
                               {"shift", scenario.shift()}};
      }
      scene["curriculum"] = o.curriculum;
      scene["seed"] = seed;
      scene["trial"] = trial;
      scene["scenario_seed"] = hlmpc::trial_seed(seed, trial);
      scene["outcome"] = hlmpc::to_string(ep.outcome);
      scene["duration_s"] = ep.duration;
      scene["first_contact"] = hlmpc::to_string(ep.first_contact);
      if (std::isfinite(ep.first_contact_time))
        scene["first_contact_time_s"] = ep.first_contact_time;
      scene["lane_lines"] =
          std::vector<double>(scenario.lane_lines().begin(), scenario.lane_lines().end());
      scene["lateral_bounds"] = {problem.settings().lateral_min, problem.settings().lateral_max};
      scene["z"] = std::vector<double>(z.data(), z.data() + z.size());
      scene["decision_period"] = std::isfinite(eo.decision_period)
                                     ? nlohmann::json(eo.decision_period)
                                     : nlohmann::json("once");
      nlohmann::json taken = nlohmann::json::array();
      for (const auto& [time, zt] : decisions) {
        taken.push_back(
            {{"t", time}, {"z", std::vector<double>(zt.data(), zt.data() + zt.size())}});
      }
      scene["decisions"] = taken;
      scene["input_bounds"] = {
          {problem.settings().input_lower(0), problem.settings().input_upper(0)},
          {problem.settings().input_lower(1), problem.settings().input_upper(1)}};
      // null for an unbounded rate (the paper's MPC).
      const auto rate = [](double v) {
        return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
      };
      const auto& ms = problem.settings();
      scene["mpc"] = std::string(hlmpc::to_string(actuation_for(o)));
      scene["goal"] = eo.moving_goal ? "moving" : "static";
      scene["input_rate_bounds"] = {{rate(ms.input_rate_lower(0)), rate(ms.input_rate_upper(0))},
                                    {rate(ms.input_rate_lower(1)), rate(ms.input_rate_upper(1))}};
      hlmpc::write_file_atomically(dir / "scene.json", scene.dump(2) + "\n");
      std::printf(
          "%s, %s after %.1f s (%d steps, %d fallback); wrote %s/{episode,plan,traffic}.csv\n",
          display_name(o.method).c_str(), std::string(hlmpc::to_string(ep.outcome)).c_str(),
          ep.duration, ep.steps, ep.fallback_steps, out.c_str());
      if (plot) return run_plot_script("plot_episode.py", {out}) ? 0 : 3;
      std::printf("plot: /usr/bin/python3 scripts/plot_episode.py %s (or run with --plot)\n",
                  out.c_str());
      return 0;
    });
  } catch (const std::exception& e) {
    std::cerr << "hlmpc-episode: " << e.what() << "\n";
    return 2;
  }
}
