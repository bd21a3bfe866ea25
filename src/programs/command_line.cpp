// The programs' common command-line flags (command_line.hpp).
#include "programs/command_line.hpp"

#include <exception>

namespace programs {

void add_simulator_options(CLI::App& app, std::string& sim, std::string& road) {
  app.add_option("--sim", sim,
                 "numeric (hlmpc's own traffic) or sumo (co-simulation with SUMO; trials run one "
                 "at a time)")
      ->check(CLI::IsMember({"numeric", "sumo"}))
      ->capture_default_str();
  app.add_option("--road", road, "with --sim sumo: straight or ring (a curved ring-road section)")
      ->check(CLI::IsMember({"straight", "ring"}))
      ->capture_default_str();
}

void add_decision_period_option(CLI::App& app, CommonOptions& o) {
  app.add_option("--decision-period", o.decision_period,
                 "seconds between decisions of z, once (the paper: z held from t = 0), or policy "
                 "(the period the policy was trained with; once for mpc-he)")
      ->check([](const std::string& v) {
        if (v == "policy") return std::string();
        try {
          parse_decision_period(v);
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
        return std::string();
      })
      ->capture_default_str();
}

void add_solver_option(CLI::App& app, CommonOptions& o) {
  app.add_option("--solver", o.solver,
                 "MPC solver: active-set (the default, docs/mpc.md) or structured (interior "
                 "point)")
      ->check(CLI::IsMember({"structured", "active-set"}))
      ->capture_default_str();
}

void add_common_options(CLI::App& app, CommonOptions& o) {
  app.add_option_function<std::string>(
         "--method", [&o](const std::string& name) { o.method = method_names().at(name); },
         "mpc-he, mpc-crl, mpc-rl or mpc-se3-crl")
      ->required()
      ->check(CLI::IsMember({"mpc-he", "mpc-crl", "mpc-rl", "mpc-se3-crl"}));
  app.add_option("--policy", o.policy,
                 "a learned method's policy file (default: the shipped policy, "
                 "share/hlmpc/policies/METHOD.json)");
  app.add_option("--scenario", o.scenario, "paper (spec §4) or reference (spec §4b)")
      ->check(CLI::IsMember({"paper", "reference"}))
      ->capture_default_str();
  add_simulator_options(app, o.sim, o.road);
  app.add_option("--curriculum", o.curriculum, "scenario setting 1, 2 or 3")
      ->check(CLI::Range(1, 3))
      ->capture_default_str();
  app.add_option("--max-iterations", o.max_iterations, "MPC iteration cap per solve")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  add_mpc_option(app, o);
}

void add_mpc_option(CLI::App& app, CommonOptions& o) {
  app.add_option("--mpc", o.mpc,
                 "the MPC's actuation: paper (input bounds only), rate-limited (a passenger "
                 "car's jerk and steering-rate bounds too, docs/mpc.md), or policy (the one the "
                 "policy was trained with; " +
                     std::string(hlmpc::to_string(default_actuation)) + " for mpc-he)")
      ->check(CLI::IsMember({"paper", "rate-limited", "policy"}))
      ->capture_default_str();
  app.add_option("--goal", o.goal,
                 "the MPC's goal over the horizon: static (the paper: the gap's centre now, at "
                 "every stage), moving (moving on at the gap's current speed, docs/mpc.md), or "
                 "policy (the one the policy was trained with; " +
                     std::string(default_goal_name) +
                     " for mpc-he and hlmpc-search; hlmpc-train: the preset's, moving for hlmpc, "
                     "static for paper)")
      ->check(CLI::IsMember({"static", "moving", "policy"}))
      ->capture_default_str();
}

}  // namespace programs
