// Shared by the hlmpc programs and the Python module: method names, the common options, scenario,
// solver and decision-source selection, the progress line, CSV cells. The command-line flags that
// set the options are in command_line.hpp.
#pragma once

#include <unistd.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "hlmpc/closed_loop/decision.hpp"
#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/distributed/launch.hpp"
#include "hlmpc/learning/policy.hpp"
#include "hlmpc/mpc/actuation.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/scenario/lane_change_scenario.hpp"
#include "hlmpc/scenario/reference_scenario.hpp"
#include "programs/files.hpp"
#include "programs/mpc_defaults.hpp"
#include "programs/run_config.hpp"
#include "programs/solvers.hpp"
#if HLMPC_HAVE_SUMO
#include "hlmpc/sumo/sumo_scenario.hpp"
#endif

namespace programs {

/// The method's command-line name ("mpc-crl", ...).
inline std::string command_name(Method m) {
  return std::string(hlmpc::name_of(m));
}

/// The method's name in the paper's Table I ("MPC-CRL", ...).
inline std::string display_name(Method m) {
  switch (m) {
    case Method::he:
      return "MPC-HE";
    case Method::crl:
      return "MPC-CRL";
    case Method::rl:
      return "MPC-RL";
    case Method::se3_crl:
      return "MPC-SE3-CRL";
  }
  return "?";
}

/// The decision period an episode of `source` runs with under the options: --decision-period,
/// or, by default, the period the policy was trained with (once for MPC-HE).
template <class D>
double decision_period_for(const CommonOptions& o, const D& source) {
  if (o.decision_period) return o.decision_period->seconds;
  if constexpr (requires { source.policy->schedule(); }) {
    return source.policy->schedule().period;
  } else {
    return hlmpc::decide_once;
  }
}

/// The policy file the options' learned method runs: --policy, or the shipped one (announced once
/// on stderr when `announce`). Throws std::invalid_argument for a missing file.
inline std::string policy_path(const CommonOptions& o, bool announce) {
  if (!o.policy.empty()) {
    check_input_file(o.policy, "--policy");
    return o.policy;
  }
  const std::string path = shipped_policy(command_name(o.method)).string();
  if (announce && hlmpc::distributed::launched_rank() == 0) {  // once, not once per MPI rank
    std::fprintf(stderr, "%s: no --policy given, using the shipped policy %s\n",
                 display_name(o.method).c_str(), path.c_str());
  }
  return path;
}

/// The goal the options run the MPC with (--goal; "policy" reads the policy file's training
/// record). Defined in policies.cpp, the one file that parses policy files.
Goal goal_for(const CommonOptions& o);

/// Whether the options run the MPC with the moving goal (goal_for).
inline bool moving_goal_for(const CommonOptions& o) {
  return goal_for(o) == Goal::moving;
}

/// The plant the options run the closed loop in (--plant; "policy" reads the policy file's
/// training record). Defined in policies.cpp.
hlmpc::PlantKind plant_for(const CommonOptions& o);

/// The world the options' episodes run in, set on `episode`: the MPC's goal and the plant
/// (goal_for, plant_for), with the MPC predicting over the plant's dead time (docs/plant.md;
/// nothing changes with the ideal plant, which has none).
inline void set_world(const CommonOptions& o, hlmpc::EpisodeOptions& episode) {
  episode.moving_goal = moving_goal_for(o);
  episode.plant = hlmpc::PlantSettings::of(plant_for(o));
  episode.predict_dead_time = true;
  // Reacting traffic: 5 s past the merge for what it costs the new follower.
  episode.follow_up = o.traffic == hlmpc::TrafficModel::reactive ? 5.0 : 0.0;
}

/// The actuation the options run the MPC with (--mpc; "policy" reads the policy file's training
/// record). Defined in policies.cpp.
hlmpc::Actuation actuation_for(const CommonOptions& o);

/// The MPC settings of the options' actuation, for scenario type Sc with `scenario` settings
/// (its road bounds).
template <class Sc>
hlmpc::MpcSettings<Car> mpc_settings_for(const CommonOptions& o,
                                         const typename Sc::Settings& scenario) {
  return hlmpc::mpc_settings_for<Sc, Car>(
      scenario, hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, actuation_for(o)));
}

/// A real-time solver S for `problem` with the options' iteration cap.
template <class S>
S make_solver(const CommonOptions& o, const hlmpc::MpcProblem<Car>& problem) {
  typename S::Settings s;
  s.max_iterations = o.max_iterations;
  return S(problem, s);
}

/// Calls f with the solver named by the options, built for `problem` with their iteration cap.
template <class F>
decltype(auto) with_solver(const CommonOptions& o, const hlmpc::MpcProblem<Car>& problem, F&& f) {
  if (o.solver == SolverKind::structured) {
    auto solver = make_solver<hlmpc::StructuredSolver<Car>>(o, problem);
    return f(solver);
  }
  auto solver = make_solver<hlmpc::ActiveSetSolver<Car>>(o, problem);
  return f(solver);
}

/// The decision layout a method's policy must have.
inline hlmpc::LayoutKind layout_of(Method m) {
  return m == Method::se3_crl ? hlmpc::LayoutKind::se3 : hlmpc::LayoutKind::augmented;
}

/// The policy of a learned method's options (policy_path, announced), checked against the
/// method's layout. Throws std::invalid_argument with a message for the wrong layout. Defined in
/// policies.cpp.
hlmpc::Policy load_method_policy(const CommonOptions& o);

/// Returns f(decision_source) for the method's decision source: the human expert for mpc-he, else
/// the policy of --policy (checked against the method's layout). Throws std::invalid_argument
/// with a message when a learned method has no policy or the wrong one.
template <class F>
auto with_decision_source(const CommonOptions& o, const hlmpc::MpcSettings<Car>& mpc, F&& f) {
  if (o.method == Method::he) {
    if (!o.policy.empty()) throw std::invalid_argument("--method mpc-he takes no --policy");
    hlmpc::HumanExpert expert;
    expert.state_weight = mpc.state_weight;
    return f(expert);
  }
  const hlmpc::Policy policy = load_method_policy(o);
  if (layout_of(o.method) == hlmpc::LayoutKind::se3) {
    return f(hlmpc::PolicyDecision<hlmpc::Se3Layout>{&policy});
  }
  return f(hlmpc::PolicyDecision<hlmpc::AugmentedLayout>{&policy});
}

/// Sets the options' traffic on a scenario's settings; throws std::invalid_argument where the
/// scenario has no reacting traffic (only the paper scenario in the numerical world has).
template <class Settings>
void set_traffic(const CommonOptions& o, Settings& settings) {
  if constexpr (requires { settings.traffic = hlmpc::TrafficModel::paper; }) {
    settings.traffic = o.traffic;
    settings.reactive = reactive_flow_for(o.drivers);
  } else if (o.traffic != hlmpc::TrafficModel::paper) {
    throw std::invalid_argument(
        "--traffic reactive: only the paper scenario in the numerical world (--scenario paper "
        "--sim numeric) has reacting traffic");
  }
}

/// Calls f(tag, settings) with a null pointer of the numerical world's scenario type named by
/// the options (--scenario paper or reference) and its curriculum's settings, the options'
/// traffic set on them.
template <class F>
decltype(auto) with_numeric_scenario(const CommonOptions& o, F&& f) {
  if (o.scenario == ScenarioKind::reference) {
    auto settings = hlmpc::ReferenceScenarioSettings::curriculum(o.curriculum);
    set_traffic(o, settings);
    return f(static_cast<hlmpc::ReferenceScenario*>(nullptr), settings);
  }
  auto settings = hlmpc::LaneChangeSettings::curriculum(o.curriculum);
  set_traffic(o, settings);
  return f(static_cast<hlmpc::LaneChangeScenario*>(nullptr), settings);
}

/// Calls f(Sc{}) with the scenario type named by the options (--scenario paper or reference;
/// --sim sumo: the paper's scenario in SUMO) — the tag argument carries the type; f receives the
/// curriculum's settings as its second argument.
template <class F>
int with_scenario(const CommonOptions& o, F&& f) {
  if (o.sim == Simulator::sumo) {
    if (o.scenario != ScenarioKind::paper) {
      throw std::invalid_argument("--sim sumo runs the paper scenario only, not --scenario " +
                                  std::string(hlmpc::name_of(o.scenario)));
    }
#if HLMPC_HAVE_SUMO
    auto settings = hlmpc::SumoLaneChangeSettings::curriculum(o.curriculum);
    set_traffic(o, settings);
    settings.network.road =
        o.road == Road::ring ? hlmpc::SumoRoad::ring : hlmpc::SumoRoad::straight;
    return f(static_cast<hlmpc::SumoLaneChangeScenario*>(nullptr), settings);
#else
    throw std::invalid_argument(
        "--sim sumo: this build has no SUMO co-simulation (install Debian's sumo package and "
        "reconfigure)");
#endif
  }
  if (o.road != Road::straight) throw std::invalid_argument("--road needs --sim sumo");
  return with_numeric_scenario(o, std::forward<F>(f));
}

/// Worker threads for `requested` under simulator `sim`: libsumo runs one simulation per
/// process, so SUMO runs use one (and say so when more were asked for).
inline int threads_for(Simulator sim, int requested) {
  if (sim != Simulator::sumo) return requested;
  if (requested != 1) {
    std::fprintf(stderr,
                 "note: with --sim sumo the episodes run one at a time (libsumo runs one "
                 "simulation per process)\n");
  }
  return 1;
}

/// A progress line on stderr, "label done/total, rate/s, ETA", redrawn at most 4 times a second.
class ProgressLine {
 public:
  ProgressLine(std::string label, std::string unit)
      : label_(std::move(label)), unit_(std::move(unit)) {}
  void update(int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    // On a terminal the line is redrawn in place; in a log, one line every 10 s.
    const auto every = tty_ ? std::chrono::milliseconds(250) : std::chrono::milliseconds(10000);
    if (done < total && now - last_ < every) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? (total - done) / rate : 0.0;
    std::fprintf(stderr, "%s%s %d/%d, %.1f %s/s, ETA %.0f s%s", tty_ ? "\r" : "", label_.c_str(),
                 done, total, rate, unit_.c_str(), eta, tty_ ? "   " : "\n");
    if (done == total && tty_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::string label_, unit_;
  bool tty_ = ::isatty(2) != 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

/// A double as a CSV/JSON-safe number: shortest round-trip form; "nan" never appears in CSV
/// (empty cell instead).
inline std::string cell(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace programs
