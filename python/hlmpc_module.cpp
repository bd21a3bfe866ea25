// The `hlmpc` Python module: the MPC, the evaluation harness, episodic rollouts for learning
// loops, and policy files, with NumPy arrays in and out. It calls the same code as the programs
// (the programs library, src/programs/), so it gives the same numbers.
#include <dlfcn.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hlmpc/core/parallel.hpp"
#include "hlmpc/learning/curriculum.hpp"
#include "hlmpc/learning/presets.hpp"
#include "programs/environments.hpp"
#include "programs/evaluation.hpp"
#include "programs/mpc_defaults.hpp"
#include "programs/policies.hpp"
#include "programs/solve.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using programs::Car;

namespace {

// ---- JSON <-> Python ------------------------------------------------------------------------

nlohmann::json to_json(const py::handle& o) {
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) return o.cast<long long>();
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : o.cast<py::dict>()) j[py::str(k).cast<std::string>()] = to_json(v);
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : o) j.push_back(to_json(v));
    return j;
  }
  if (py::hasattr(o, "tolist")) return to_json(o.attr("tolist")());  // NumPy arrays and scalars
  throw py::value_error("cannot read a " + py::str(o.get_type()).cast<std::string>() +
                        " as JSON (use dict, list, number, str, bool, None or numpy arrays)");
}

py::object to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

template <class M>
py::array_t<double> rows_of(const M& m) {  // columns of m become rows (time runs down)
  py::array_t<double> a({static_cast<py::ssize_t>(m.cols()), static_cast<py::ssize_t>(m.rows())});
  auto v = a.mutable_unchecked<2>();
  for (py::ssize_t c = 0; c < m.cols(); ++c) {
    for (py::ssize_t r = 0; r < m.rows(); ++r) v(c, r) = m(r, c);
  }
  return a;
}

// ---- the data directory, found from this module's file ---------------------------------------

void set_data_directory() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&set_data_directory), &info) == 0 || !info.dli_fname) return;
  std::error_code ec;
  // build/python/hlmpc*.so -> build/share/hlmpc; <prefix>/lib/python3/dist-packages/hlmpc*.so ->
  // <prefix>/share/hlmpc.
  for (fs::path p = fs::absolute(info.dli_fname, ec).parent_path(); !p.empty();
       p = p.parent_path()) {
    if (fs::is_directory(p / "share" / "hlmpc" / "policies", ec)) {
      if (!std::getenv("HLMPC_DATA_DIR"))
        programs::data_directory_override() = p / "share" / "hlmpc";
      return;
    }
    if (p == p.root_path()) return;
  }
}

// ---- solve ---------------------------------------------------------------------------------

py::object solve(const py::object& instance, const std::optional<std::string>& solver,
                 const std::string& mpc) {
  const nlohmann::json doc = to_json(instance);
  hlmpc::from_string<hlmpc::Actuation>(mpc, "mpc");  // checked before any instance is read
  std::vector<hlmpc::io::JsonInstance<Car>> parsed;
  try {
    parsed = programs::read_instances(doc, mpc);
  } catch (const nlohmann::json::exception& e) {
    throw py::value_error(std::string("bad input: ") + e.what());
  }
  py::list out;
  for (const auto& item : parsed) {
    const std::string name = programs::solver_name_for(item, solver.value_or(""));
    hlmpc::SolveResult<Car> r;
    {
      py::gil_scoped_release release;
      r = programs::solve_one(item, name);
    }
    py::dict d = to_python(hlmpc::io::result_to_json(r));
    d["x"] = rows_of(r.x);
    d["u"] = rows_of(r.u);
    out.append(d);
  }
  return doc.is_array() ? py::object(out) : py::object(out[0]);
}

// ---- evaluate ------------------------------------------------------------------------------

programs::CommonOptions common_options(const std::string& method, const std::string& scenario,
                                       int curriculum, const std::optional<std::string>& solver,
                                       const std::optional<std::string>& policy,
                                       const std::string& mpc = "policy",
                                       const std::string& goal = "policy",
                                       const std::string& plant = "policy",
                                       const std::string& traffic = "paper",
                                       const std::string& drivers = "mix") {
  if (curriculum < 1 || curriculum > 3) {
    throw py::value_error("curriculum = " + std::to_string(curriculum) + ": must be 1, 2 or 3");
  }
  programs::CommonOptions o;
  o.method = hlmpc::from_string<programs::Method>(method, "method");
  o.scenario = hlmpc::from_string<programs::ScenarioKind>(scenario, "scenario");
  o.curriculum = curriculum;
  if (solver) o.solver = hlmpc::from_string<programs::SolverKind>(*solver, "solver");
  o.mpc = programs::choice_or_policy<hlmpc::Actuation>(mpc, "mpc");
  o.goal = programs::choice_or_policy<programs::Goal>(goal, "goal");
  o.plant = programs::choice_or_policy<hlmpc::PlantKind>(plant, "plant");
  o.traffic = hlmpc::from_string<hlmpc::TrafficModel>(traffic, "traffic");
  o.drivers = hlmpc::from_string<programs::DriverMix>(drivers, "drivers");
  o.policy = policy.value_or("");
  return o;
}

std::string decision_period_text(const py::object& period) {
  if (py::isinstance<py::str>(period)) return period.cast<std::string>();
  const double v = period.cast<double>();
  if (std::isinf(v) && v > 0) return "once";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

py::object evaluate(const std::string& method, int trials, std::uint64_t seed,
                    const std::optional<std::string>& policy, int curriculum,
                    const std::string& scenario, const std::optional<std::string>& solver,
                    int threads, const py::object& decision_period, const std::string& mpc,
                    const std::string& goal, const std::string& plant, const std::string& traffic,
                    const std::string& drivers) {
  programs::EvaluationRequest r;
  r.common = common_options(method, scenario, curriculum, solver, policy, mpc, goal, plant, traffic,
                            drivers);
  r.common.decision_period =
      programs::decision_period_or_policy(decision_period_text(decision_period), "decision_period");
  r.trials = trials;
  r.seed = seed;
  r.threads = threads;
  hlmpc::Evaluation ev;
  {
    py::gil_scoped_release release;
    ev = programs::run_evaluation(r);
  }
  py::dict d = to_python(programs::evaluation_summary(r, ev));
  py::list outcomes, durations;
  for (const auto& t : ev.trials) {
    outcomes.append(hlmpc::to_string(t.outcome).data());
    durations.append(t.duration);
  }
  d["trial_outcomes"] = outcomes;
  d["trial_durations"] = durations;
  return d;
}

// ---- LaneChangeEnv ---------------------------------------------------------------------------

const char* outcome_name(hlmpc::Outcome o) {
  return hlmpc::to_string(o).data();
}

/// One closed-loop world for episodic RL: a scenario family, its curriculum, the MPC.
class LaneChangeEnv {
  using Result = programs::FixedDecisionRollout;

  // Throws std::invalid_argument (ValueError) for a bad z.
  Result run(const Eigen::VectorXd& z, std::uint64_t seed, bool record) const {
    return programs::roll_out_fixed_decision(options_, layout_, z, seed, record);
  }

 public:
  LaneChangeEnv(const std::string& scenario, int curriculum,
                const std::optional<std::string>& solver, const std::string& layout,
                const std::string& mpc, const std::string& goal, const std::string& plant)
      : options_(
            common_options("mpc-he", scenario, curriculum, solver, std::nullopt, mpc, goal, plant)),
        layout_(hlmpc::from_string<hlmpc::LayoutKind>(layout, "layout")) {}

  py::array_t<double> reset(std::uint64_t seed) {
    seed_ = seed;
    const hlmpc::Observation o = programs::initial_observation(options_, seed);
    return py::array_t<double>(o.size(), o.data());
  }

  py::dict rollout(const Eigen::VectorXd& z, bool record) {
    if (!seed_) throw py::value_error("rollout before reset(seed): no scenario yet");
    Result r;
    {
      py::gil_scoped_release release;
      r = run(z, *seed_, record);
    }
    return to_dict(r);
  }

  py::list rollouts(const Eigen::MatrixXd& zs, const std::vector<std::uint64_t>& seeds,
                    int threads) {
    if (static_cast<std::size_t>(zs.rows()) != seeds.size()) {
      throw py::value_error("rollouts: zs has " + std::to_string(zs.rows()) + " rows but seeds " +
                            std::to_string(seeds.size()) + " entries");
    }
    if (threads < 0)
      throw py::value_error("threads = " + std::to_string(threads) + ": must be >= 0");
    std::vector<Result> results(seeds.size());
    {
      py::gil_scoped_release release;
      hlmpc::parallel_for(seeds.size(), hlmpc::worker_count(threads, seeds.size()),
                          [&](int /*worker*/, std::size_t i) {
                            const auto k = static_cast<Eigen::Index>(i);
                            results[i] = run(zs.row(k).transpose(), seeds[i], false);
                          });
    }
    py::list out;
    for (const auto& r : results) out.append(to_dict(r));
    return out;
  }

  int decision_size() const { return hlmpc::decision_size(layout_); }
  std::string layout() const { return std::string(hlmpc::to_string(layout_)); }

  py::dict to_dict(const Result& r) const {
    const auto& ep = r.episode;
    py::dict d;
    d["outcome"] = outcome_name(ep.outcome);
    d["merged"] = ep.merged;
    d["duration"] = ep.duration;
    d["steps"] = ep.steps;
    d["collision_steps"] = ep.collision_steps;
    d["contact_speed_sq_sum"] = ep.collision_speed_sq;
    d["r_dv"] = r.r_dv;
    d["r_lc"] = r.r_lc;
    d["reward"] = options_.curriculum == 1 ? r.r_dv : r.r_lc;
    if (!ep.log.empty()) {
      const auto n = static_cast<py::ssize_t>(ep.log.size());
      py::array_t<double> x({n, static_cast<py::ssize_t>(Car::nx)});
      py::array_t<double> u({n, static_cast<py::ssize_t>(Car::nu)});
      auto xv = x.mutable_unchecked<2>();
      auto uv = u.mutable_unchecked<2>();
      py::list traffic;
      for (py::ssize_t s = 0; s < n; ++s) {
        const auto& rec = ep.log[s];
        for (int i = 0; i < Car::nx; ++i) xv(s, i) = rec.x(i);
        for (int i = 0; i < Car::nu; ++i) uv(s, i) = rec.control.u(i);
        // Per obstacle: x, y, heading, length, width, speed.
        py::array_t<double> t({static_cast<py::ssize_t>(rec.traffic.size()), py::ssize_t{6}});
        auto tv = t.mutable_unchecked<2>();
        for (std::size_t k = 0; k < rec.traffic.size(); ++k) {
          const auto& o = rec.traffic[k];
          const double row[6] = {o.body.x,      o.body.y,     o.body.heading,
                                 o.body.length, o.body.width, o.speed};
          for (int c = 0; c < 6; ++c) tv(static_cast<py::ssize_t>(k), c) = row[c];
        }
        traffic.append(t);
      }
      d["states"] = x;
      d["inputs"] = u;
      d["traffic"] = traffic;
    }
    return d;
  }

  programs::CommonOptions options_;
  hlmpc::LayoutKind layout_ = hlmpc::LayoutKind::augmented;
  std::optional<std::uint64_t> seed_;
};

// ---- DecisionEnv -------------------------------------------------------------------------------

/// hlmpc::DecisionEnvironment for Python, in Gymnasium's conventions.
class DecisionEnv {
 public:
  DecisionEnv(const std::string& scenario, int curriculum, const py::object& decision_period,
              const std::optional<std::string>& solver, const std::string& layout,
              const std::string& mpc, const std::string& goal, const std::string& plant)
      : options_(common_options("mpc-he", scenario, curriculum, solver, std::nullopt, mpc, goal,
                                plant)) {
    hlmpc::DecisionEnvironmentOptions eo;
    eo.layout = hlmpc::from_string<hlmpc::LayoutKind>(layout, "layout");
    eo.decision_period = py::isinstance<py::str>(decision_period)
                             ? programs::DecisionPeriod::parse(decision_period.cast<std::string>(),
                                                               "decision_period")
                                   .seconds
                             : decision_period.cast<double>();
    eo.collision_weight = curriculum == 3 ? 2.0 : 1.0;
    programs::set_world(options_, eo.episode);
    options_env_ = eo;
    env_ = programs::make_decision_environment(options_, eo);
  }

  py::tuple reset(std::uint64_t seed) {
    const hlmpc::TimedObservation o = env_->reset(seed);
    started_ = true;
    py::dict info;
    info["scenario_seed"] = seed;
    info["time"] = o(10);
    return py::make_tuple(array_of(o), info);
  }

  /// Steps without the GIL (for step_batch).
  hlmpc::DecisionStep step_released(const Eigen::VectorXd& z) {
    if (!started_) throw py::value_error("step before reset(seed): no episode yet");
    return env_->step(z);
  }

  py::tuple step(const Eigen::VectorXd& z) {
    if (!started_) throw py::value_error("step before reset(seed): no episode yet");
    hlmpc::DecisionStep s;
    {
      py::gil_scoped_release release;
      s = env_->step(z);
    }
    return to_tuple(s);
  }

  py::tuple to_tuple(const hlmpc::DecisionStep& s) const {
    py::dict info;
    info["time"] = s.observation(10);
    info["decisions"] = env_->decisions();
    if (s.terminated || s.truncated) info["outcome"] = outcome_name(s.outcome);
    return py::make_tuple(array_of(s.observation), s.reward, s.terminated, s.truncated, info);
  }

  int decision_size() const { return hlmpc::decision_size(options_env_.layout); }
  double decision_period() const { return options_env_.decision_period; }

 private:
  static py::array_t<double> array_of(const hlmpc::TimedObservation& o) {
    return py::array_t<double>(o.size(), o.data());
  }

  programs::CommonOptions options_;
  hlmpc::DecisionEnvironmentOptions options_env_;
  std::unique_ptr<programs::AnyDecisionEnvironment> env_;
  bool started_ = false;
};

py::list step_batch(const std::vector<DecisionEnv*>& envs, const Eigen::MatrixXd& zs, int threads) {
  if (static_cast<std::size_t>(zs.rows()) != envs.size()) {
    throw py::value_error("step_batch: zs has " + std::to_string(zs.rows()) + " rows but envs " +
                          std::to_string(envs.size()) + " entries");
  }
  if (threads < 0) throw py::value_error("threads = " + std::to_string(threads) + ": must be >= 0");
  for (std::size_t i = 0; i < envs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (envs[i] == envs[j]) throw py::value_error("step_batch: an environment appears twice");
    }
  }
  std::vector<hlmpc::DecisionStep> steps(envs.size());
  {
    py::gil_scoped_release release;
    hlmpc::parallel_for(
        envs.size(), hlmpc::worker_count(threads, envs.size()), [&](int /*worker*/, std::size_t i) {
          steps[i] = envs[i]->step_released(zs.row(static_cast<Eigen::Index>(i)).transpose());
        });
  }
  py::list out;
  for (std::size_t i = 0; i < envs.size(); ++i) out.append(envs[i]->to_tuple(steps[i]));
  return out;
}

// ---- policies ------------------------------------------------------------------------------

hlmpc::PolicyFile load_policy(const std::string& path) {
  try {
    programs::check_input_file(path, "path");
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  return programs::read_policy_file(path);
}

void save_policy(const std::string& path, const hlmpc::PolicyFile& f, bool with_optimiser) {
  try {
    programs::prepare_output_file(path, "path");
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  hlmpc::PolicyFile copy = f;
  copy.has_optimiser = with_optimiser && f.has_optimiser;
  programs::write_policy_file(path, copy);
}

hlmpc::PolicyFile new_policy(const std::string& layout, std::uint64_t seed,
                             const std::vector<int>& hidden, const std::string& output_map,
                             const std::string& scenario, const py::object& decision_period,
                             const std::string& goal) {
  const programs::Goal trained_goal = hlmpc::from_string<programs::Goal>(goal, "goal");
  const auto kind = hlmpc::from_string<hlmpc::LayoutKind>(layout, "layout");
  const auto map = hlmpc::from_string<programs::OutputMapKind>(output_map, "output_map");
  const auto scenario_kind = hlmpc::from_string<programs::ScenarioKind>(scenario, "scenario");
  const programs::DecisionPeriod period =
      programs::DecisionPeriod::parse(decision_period_text(decision_period), "decision_period");
  const auto schedule = period.redecides() ? hlmpc::DecisionSchedule::every(period.seconds)
                                           : hlmpc::DecisionSchedule::once();
  double lane_y = 0;
  const auto norm = [&] {
    if (scenario_kind == programs::ScenarioKind::reference) {
      const auto c = hlmpc::crl_curriculum<hlmpc::ReferenceScenario>();
      lane_y = hlmpc::ReferenceScenario(c.stages.front().scenario, 0).ego_start().y;
      return hlmpc::normalisation_for(c, 2000, schedule.frame);
    }
    const auto c = hlmpc::crl_curriculum<hlmpc::LaneChangeScenario>();
    lane_y = hlmpc::LaneChangeScenario(c.stages.front().scenario, 0).ego_start().y;
    return hlmpc::normalisation_for(c, 2000, schedule.frame);
  }();
  hlmpc::LearnerPreset preset = hlmpc::LearnerPreset::hlmpc_default();
  preset.relative_output_map = map == programs::OutputMapKind::relative;
  preset.schedule = schedule;
  hlmpc::Policy policy =
      hlmpc::Policy::create(kind, norm, seed, preset.output_map(kind, lane_y), hidden);
  policy.set_schedule(schedule);
  const auto np = policy.network().parameters().size();
  // The goal it is trained for travels with the file, as hlmpc-train's do, so that hlmpc-eval's
  // --goal policy evaluates it with that goal.
  return hlmpc::PolicyFile{std::move(policy), hlmpc::Adam(np),
                           nlohmann::json{{"goal", hlmpc::name_of(trained_goal)}}, false};
}

}  // namespace

PYBIND11_MODULE(hlmpc, m) {
  m.doc() =
      "hlmpc: learning-based high-level MPC for the chance-aware lane change.\n\n"
      "solve() one MPC instance, evaluate() a method over seeded trials, LaneChangeEnv for "
      "episodic RL (rollouts in C++ threads), load_policy()/save_policy() for policy files. "
      "See docs/python.md.";
  set_data_directory();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::builtin_exception&) {
      throw;  // pybind11's own (value_error, ...): its translator sets them
    } catch (const std::invalid_argument& e) {  // hlmpc::invalid_argument derives from it
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::runtime_error& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });

  m.def("solve", &solve, py::arg("instance"), py::arg("solver") = py::none(),
        py::arg("mpc") = std::string(hlmpc::to_string(programs::default_actuation)),
        "Solves one MPC instance given as a dict (or a list of them) with the keys of "
        "hlmpc-solve's JSON (docs/solve_json.md); mpc: the MPC of instances without an 'mpc' "
        "key, 'paper' or 'rate-limited'. Returns a dict with the same keys; 'x' "
        "(N+1 x 6) and 'u' (N x 2) are numpy arrays. Bad input raises ValueError with "
        "hlmpc-solve's message.");
  m.def("evaluate", &evaluate, py::arg("method"), py::arg("trials"), py::arg("seed"),
        py::arg("policy") = py::none(), py::arg("curriculum") = 3, py::arg("scenario") = "paper",
        py::arg("solver") = py::none(), py::arg("threads") = 0,
        py::arg("decision_period") = "policy", py::arg("mpc") = "policy",
        py::arg("goal") = "policy", py::arg("plant") = "policy", py::arg("traffic") = "paper",
        py::arg("drivers") = "mix",
        "Evaluates a method (mpc-he, mpc-crl, mpc-rl, mpc-se3-crl) over `trials` seeded "
        "closed-loop trials, as hlmpc-eval does: the same numbers and the keys of its --json "
        "summary, plus trial_outcomes and trial_durations (per trial, in order). A learned "
        "method without `policy` uses its shipped policy. decision_period: 'policy' (the "
        "policy file's), 'once', or seconds; mpc: 'paper', 'rate-limited' (input-rate bounds, "
        "docs/mpc.md) or 'policy' (the one the policy was trained with); goal: 'static' (the "
        "paper's), 'moving' (docs/mpc.md) or 'policy' (the policy's; moving for mpc-he); plant: "
        "'ideal' (the paper's), 'passenger-car' (actuators and saturating tyres, "
        "docs/plant.md) or 'policy' (the policy's; ideal for mpc-he); traffic: 'paper' or "
        "'reactive' (docs/traffic.md); drivers: 'mix', 'yielding', 'ignoring' or 'closing'.");

  py::class_<LaneChangeEnv>(m, "LaneChangeEnv",
                            "The lane-change world for episodic RL: reset(seed) gives the "
                            "initial observation, rollout(z) runs the closed loop with decision "
                            "z, rollouts(zs, seeds) runs many in C++ threads (GIL released).")
      .def(py::init<const std::string&, int, const std::optional<std::string>&, const std::string&,
                    const std::string&, const std::string&, const std::string&>(),
           py::arg("scenario") = "paper", py::arg("curriculum") = 3, py::arg("solver") = py::none(),
           py::arg("layout") = "augmented", py::arg("mpc") = "policy", py::arg("goal") = "policy",
           py::arg("plant") = "policy",
           "scenario: paper or reference; curriculum 1-3; solver: active-set (default) or "
           "structured; layout: augmented (|z| = 13) or se3 (|z| = 4); mpc: paper, "
           "rate-limited, or policy (the programs' default for MPC-HE); goal: static (the "
           "paper's), moving (docs/mpc.md) or policy (moving, the programs' default for MPC-HE); "
           "plant: ideal, passenger-car (docs/plant.md) or policy (ideal, the programs' "
           "default).")
      .def("reset", &LaneChangeEnv::reset, py::arg("seed"),
           "Draws the scenario of `seed` (hlmpc-eval's trial i uses trial_seed(seed, i)); "
           "returns the initial observation (10,).")
      .def("rollout", &LaneChangeEnv::rollout, py::arg("z"), py::arg("record") = false,
           "Runs the episode of the last reset with decision z. Returns a dict: outcome, merged, "
           "duration, steps, collision_steps, contact_speed_sq_sum, r_dv, r_lc (NaN in "
           "curriculum 1), reward (the curriculum's: R_DV in 1, R_LC in 2 and 3); with "
           "record=True also states (steps x 6), inputs (steps x 2) and traffic (per step, "
           "obstacles x [x, y, heading, length, width, speed]).")
      .def("rollouts", &LaneChangeEnv::rollouts, py::arg("zs"), py::arg("seeds"),
           py::arg("threads") = 0,
           "Runs the episodes of seeds[k] with decisions zs[k] (K x |z|) in C++ threads "
           "(0: one per hardware thread); returns the K rollout dicts in order.")
      .def_property_readonly("decision_size", &LaneChangeEnv::decision_size, "|z|")
      .def_property_readonly("layout", &LaneChangeEnv::layout, "augmented or se3");

  py::class_<DecisionEnv>(
      m, "DecisionEnv",
      "The lane change as a sequence of decisions, in Gymnasium's conventions (without needing "
      "gymnasium): reset(seed) -> (obs, info), step(z) -> (obs, reward, terminated, truncated, "
      "info), each step one decision period of the closed-loop MPC. obs: Eq. 8 of the current "
      "scene (10) and the episode time; the rewards of an episode add up to R_LC; "
      "info['outcome'] is success, collision or timeout when it ends. A policy's decide(obs[:10], "
      "obs[10]) at every step gives the episode hlmpc-eval runs (docs/python.md).")
      .def(py::init<const std::string&, int, const py::object&, const std::optional<std::string>&,
                    const std::string&, const std::string&, const std::string&,
                    const std::string&>(),
           py::arg("scenario") = "paper", py::arg("curriculum") = 3,
           py::arg("decision_period") = 0.5, py::arg("solver") = py::none(),
           py::arg("layout") = "augmented", py::arg("mpc") = "policy", py::arg("goal") = "policy",
           py::arg("plant") = "policy",
           "scenario: paper or reference; curriculum 1-3 (c_c of R_LC: 2 in 3, else 1); "
           "decision_period: seconds or 'once'; solver: active-set (default) or structured; "
           "layout: augmented (|z| = 13) or se3 (|z| = 4); mpc: paper, rate-limited, or policy "
           "(the programs' default for MPC-HE); goal: static (the paper's), moving (docs/mpc.md) "
           "or policy (moving, the programs' default for MPC-HE); plant: ideal, passenger-car "
           "(docs/plant.md) or policy (ideal, the programs' default).")
      .def("reset", &DecisionEnv::reset, py::kw_only(), py::arg("seed"),
           "Starts the episode of scenario seed `seed` (hlmpc-eval's trial i plays "
           "trial_seed(seed, i)); returns (obs, info).")
      .def("step", &DecisionEnv::step, py::arg("z"),
           "Takes decision z (its tracking time counts from now) and runs to the next decision "
           "or the end; returns (obs, reward, terminated, truncated, info). GIL released.")
      .def_property_readonly_static(
          "observation_size", [](const py::object&) { return 11; },
          "11: Eq. 8 and the episode time")
      .def_property_readonly("decision_size", &DecisionEnv::decision_size, "|z|")
      .def_property_readonly("decision_period", &DecisionEnv::decision_period,
                             "seconds between decisions (inf: once)");
  m.def("step_batch", &step_batch, py::arg("envs"), py::arg("zs"), py::arg("threads") = 0,
        "Steps environments envs[k] with decisions zs[k] (K x |z|) in C++ threads (GIL "
        "released, 0: one per hardware thread); returns the K step tuples in order.");
  m.def("trial_seed", &hlmpc::trial_seed, py::arg("seed"), py::arg("trial"),
        "The scenario seed of trial `trial` of an evaluation seeded with `seed`.");

  py::class_<hlmpc::PolicyFile>(m, "Policy",
                                "A policy file's content: the network, its normalisation and "
                                "output map, the training record.")
      .def(
          "decide",
          [](const hlmpc::PolicyFile& f, const hlmpc::Observation& o, double t) -> Eigen::VectorXd {
            return f.policy.decide(o, t);
          },
          py::arg("observation"), py::arg("t") = 0.0,
          "The decision z for an observation (10,) taken at episode time t [s] (a re-deciding "
          "policy's network sees the time).")
      .def_property_readonly(
          "decision_period", [](const hlmpc::PolicyFile& f) { return f.policy.schedule().period; },
          "seconds between the policy's decisions (inf: once per episode)")
      .def_property_readonly(
          "layout",
          [](const hlmpc::PolicyFile& f) {
            return std::string(hlmpc::to_string(f.policy.layout()));
          },
          "augmented or se3")
      .def_property_readonly(
          "sizes", [](const hlmpc::PolicyFile& f) { return f.policy.network().sizes(); },
          "the network's layer sizes")
      .def_property(
          "parameters",
          [](const hlmpc::PolicyFile& f) -> Eigen::VectorXd {
            return f.policy.network().parameters();
          },
          [](hlmpc::PolicyFile& f, const Eigen::VectorXd& p) {
            f.policy.network().set_parameters(p);
          },
          "the flat parameter vector: layer by layer, the weight matrix (out x in, "
          "column-major), then the bias")
      .def_property_readonly(
          "normalisation_mean",
          [](const hlmpc::PolicyFile& f) -> Eigen::VectorXd {
            return f.policy.normalisation().mean;
          },
          "observation mean used to normalise the network's input")
      .def_property_readonly(
          "normalisation_scale",
          [](const hlmpc::PolicyFile& f) -> Eigen::VectorXd {
            return f.policy.normalisation().scale;
          },
          "observation scale used to normalise the network's input")
      .def(
          "output_to_decision",
          [](const hlmpc::PolicyFile& f, const Eigen::VectorXd& y, const hlmpc::Observation& o)
              -> Eigen::VectorXd { return f.policy.output_map().apply(y, o); },
          py::arg("y"), py::arg("observation"),
          "The output map: the network's output y (|z|,) to the decision z.")
      .def_property_readonly(
          "training", [](const hlmpc::PolicyFile& f) { return to_python(f.training); },
          "the training record (method, seed, options, ...)")
      .def_property_readonly(
          "has_optimiser", [](const hlmpc::PolicyFile& f) { return f.has_optimiser; },
          "whether the file held Adam's state");
  m.def("new_policy", &new_policy, py::arg("layout") = "augmented", py::arg("seed") = 1,
        py::arg("hidden") = std::vector<int>{128, 128, 128, 128},
        py::arg("output_map") = "relative", py::arg("scenario") = "paper",
        py::arg("decision_period") = "once",
        py::arg("goal") = std::string(hlmpc::name_of(programs::default_goal)),
        "A freshly initialised policy as hlmpc-train starts one: the observation normalisation "
        "of the three curricula, the output map (relative: hlmpc's; paper: the affine one), "
        "PyTorch-style initialisation from `seed`; decision_period (seconds, or 'once') makes "
        "a re-deciding policy (the ego observation frame and OutputMap::reactive, "
        "docs/learning.md); goal ('moving', the programs' default, or 'static') is recorded in "
        "its training record, so that the programs evaluate it with that goal: train it with "
        "the same (the environments' goal='policy' is moving).");
  m.def("load_policy", &load_policy, py::arg("path"),
        "Reads and checks a policy file (hlmpc-train's format, docs/learning.md).");
  m.def("save_policy", &save_policy, py::arg("path"), py::arg("policy"),
        py::arg("with_optimiser") = false,
        "Writes a policy file atomically, in the format hlmpc-eval --policy loads.");
}
