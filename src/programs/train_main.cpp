// hlmpc-train: trains the high-level policy by finite-difference policy gradients through the
// closed-loop MPC (Algorithm 1) over a curriculum: mpc-crl (C1 -> C2 -> C3), mpc-rl (C3 only),
// mpc-se3-crl (the SE(3) layout through C1 -> C2 -> C3). Writes DIR/policy.json (final),
// DIR/policy_<stage>.json at each stage's end, DIR/checkpoint.json (every --checkpoint-every
// updates) and DIR/training.csv; --resume DIR continues a killed run from its checkpoint.
// With --sim sumo, --resume DIR instead fine-tunes DIR's final policy in the SUMO co-simulation
// (one stage of curriculum 3, R_LC), written to --out (default DIR/sumo); a killed fine-tuning
// run resumes from its own checkpoint in --out.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "hlmpc/io/atomic_file.hpp"
#include "hlmpc/learning/curriculum.hpp"
#include "hlmpc/learning/presets.hpp"
#include "hlmpc/learning/trainer.hpp"
#include "programs/command_line.hpp"
#include "programs/mains.hpp"
#include "programs/mpi_world.hpp"
#include "programs/options.hpp"
#include "programs/policies.hpp"
#if HLMPC_HAVE_MPI
#include "hlmpc/distributed/training.hpp"
#endif

namespace programs::train_program {

namespace fs = std::filesystem;

struct TrainOptions {
  // Method, scenario, simulator, road, solver and iteration cap, as the other programs take them.
  CommonOptions common = [] {
    CommonOptions c;
    c.method = Method::crl;
    return c;
  }();
  LearnerPresetName preset = LearnerPresetName::hlmpc;
  std::string fine_tune_from;  // --sim sumo: the numerical run whose policy.json is fine-tuned
  std::uint64_t seed = 1;
  std::string updates;
  int threads = 0;
  std::string resume;
  std::string out;
  int checkpoint_every = 10;
  bool plot = false;
  // Overrides of the preset (unset: the preset's value).
  std::optional<bool> central;
  std::optional<int> scenarios_per_update;
  std::optional<hlmpc::GradientEstimator> estimator;
  std::optional<hlmpc::PerturbationSpace> perturb;
  std::optional<int> directions;
  std::optional<double> perturbation_std;
  std::optional<bool> rank_shaping;
  std::optional<Switch> rank_shaping_switch;  // --rank-shaping as given
  std::optional<OutputMapKind> output_map;
  std::optional<double> learning_rate;
  std::optional<int> decay_every;
  std::optional<DecisionPeriod> decision_period;
  std::optional<hlmpc::RedecisionEstimator> redecision_estimator;
  std::optional<double> parameter_std;
  std::optional<SpeedReference> speed_reference;
};

// The preset with the command line's overrides applied.
hlmpc::LearnerPreset learner_for(const TrainOptions& o) {
  hlmpc::LearnerPreset p = hlmpc::LearnerPreset::named(std::string(hlmpc::name_of(o.preset)));
  hlmpc::TrainerOptions& t = p.trainer;
  if (o.estimator) t.estimator = *o.estimator;
  if (o.perturb) t.space = *o.perturb;
  if (o.central) t.central_differences = *o.central;
  if (o.scenarios_per_update) t.scenarios_per_update = *o.scenarios_per_update;
  if (o.directions) t.directions = *o.directions;
  if (o.perturbation_std) t.perturbation_std = *o.perturbation_std;
  if (o.rank_shaping) t.rank_shaping = *o.rank_shaping;
  if (o.output_map) p.relative_output_map = *o.output_map == OutputMapKind::relative;
  if (o.learning_rate) p.adam.learning_rate = *o.learning_rate;
  if (o.decay_every) p.adam.decay_every = *o.decay_every;
  if (o.decision_period) {
    p.schedule = o.decision_period->redecides()
                     ? hlmpc::DecisionSchedule::every(o.decision_period->seconds)
                     : hlmpc::DecisionSchedule::once();
  }
  if (o.redecision_estimator) t.redecision_estimator = *o.redecision_estimator;
  if (o.parameter_std) t.parameter_std = *o.parameter_std;
  if (o.speed_reference) p.speed_from_gap = *o.speed_reference == SpeedReference::gap;
  if (p.speed_from_gap && !(p.schedule.redecides() && p.relative_output_map)) {
    throw std::invalid_argument(
        "--speed-reference gap applies to re-deciding policies with the relative output map "
        "(--decision-period S), not to decisions held from t = 0 or the paper's map");
  }
  if (t.central_differences && t.estimator == hlmpc::GradientEstimator::antithetic) {
    throw std::invalid_argument(
        "--central applies to --estimator coordinate, not to the antithetic estimator");
  }
  t.validate();
  p.adam.validate();
  return p;
}

std::vector<int> parse_updates(const std::string& text, Method m, bool fine_tune,
                               const hlmpc::LearnerPreset& preset) {
  const std::size_t want = m == Method::rl || fine_tune ? 1 : 3;
  std::vector<int> v;
  if (text.empty()) {
    v = fine_tune         ? std::vector<int>{20}
        : m == Method::rl ? std::vector<int>{preset.rl_updates}
                          : preset.crl_updates;
  } else {
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
      std::size_t used = 0;
      int n = -1;
      try {
        n = std::stoi(item, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != item.size() || n < 0) {
        throw std::invalid_argument("--updates " + text + ": \"" + item +
                                    "\" is not a non-negative integer");
      }
      v.push_back(n);
    }
  }
  if (v.size() != want) {
    throw std::invalid_argument("--updates " + text + ": " + display_name(m) + " needs " +
                                std::to_string(want) + " stage length(s)");
  }
  return v;
}

template <class Sc>
hlmpc::Curriculum<Sc> curriculum_for(const TrainOptions& o, const std::vector<int>& updates,
                                     const typename Sc::Settings& c3) {
  if (!o.fine_tune_from.empty()) {
    return {{{"SUMO-C3", c3, hlmpc::lane_change_reward_with(2.0), updates[0]}}};
  }
  return o.common.method == Method::rl ? hlmpc::rl_curriculum<Sc>(updates[0])
                                       : hlmpc::crl_curriculum<Sc>(updates);
}

// The actuation this run trains with: --mpc, or default_actuation ("policy" has no policy yet).
hlmpc::Actuation training_actuation(const TrainOptions& o) {
  return o.common.mpc.value_or(default_actuation);
}

// The plant this run trains in: --plant, or a fine-tuned policy's own (default_plant without
// one).
hlmpc::PlantKind training_plant(const TrainOptions& o) {
  if (o.common.plant) return *o.common.plant;
  if (o.fine_tune_from.empty()) return default_plant;
  return plant_of(read_policy_file(fs::path(o.fine_tune_from) / "policy.json"));
}

// Whether this run trains with the moving goal: --goal, or a fine-tuned policy's own ("policy"
// without one: the preset's, moving for hlmpc, static for paper).
bool training_moving_goal(const TrainOptions& o) {
  if (o.common.goal) return *o.common.goal == Goal::moving;
  if (o.fine_tune_from.empty()) return learner_for(o).trainer.episode.moving_goal;
  return goal_of(read_policy_file(fs::path(o.fine_tune_from) / "policy.json")) == Goal::moving;
}

nlohmann::json training_json_fields(const TrainOptions& o, const hlmpc::LearnerPreset& p,
                                    const std::vector<int>& updates,
                                    const std::vector<std::string>& names, long done,
                                    const hlmpc::TrainerOptions& t) {
  return {{"method", display_name(o.common.method)},
          {"preset", p.name},
          {"solver", hlmpc::name_of(o.common.solver)},
          {"estimator", hlmpc::name_of(t.estimator)},
          {"perturb", hlmpc::name_of(t.space)},
          {"directions", t.directions},
          {"perturbation_std", t.perturbation_std},
          {"rank_shaping", t.rank_shaping},
          {"output_map",
           hlmpc::name_of(p.relative_output_map ? OutputMapKind::relative : OutputMapKind::paper)},
          {"learning_rate", p.adam.learning_rate},
          {"decay_every", p.adam.decay_every},
          {"scenario", hlmpc::name_of(o.common.scenario)},
          {"sim", hlmpc::name_of(o.common.sim)},
          {"road", hlmpc::name_of(o.common.road)},
          {"fine_tuned_from", o.fine_tune_from},
          {"seed", o.seed},
          {"stage_names", names},
          {"stage_updates", updates},
          {"updates_done", done},
          {"decision_period",
           p.schedule.redecides() ? nlohmann::json(p.schedule.period) : nlohmann::json("once")},
          {"redecision_estimator", hlmpc::name_of(t.redecision_estimator)},
          {"parameter_std", t.parameter_std},
          {"central_differences", t.central_differences},
          {"scenarios_per_update", t.scenarios_per_update},
          {"max_iterations", o.common.max_iterations}};
}

nlohmann::json training_json(const TrainOptions& o, const hlmpc::LearnerPreset& p,
                             const std::vector<int>& updates, const std::vector<std::string>& names,
                             long done) {
  const hlmpc::TrainerOptions& t = p.trainer;
  nlohmann::json j = training_json_fields(o, p, updates, names, done, t);
  // Recorded where it is not the paper's, so that the paper's runs write the files they wrote
  // before input-rate bounds existed (actuation_of reads a missing key as the paper's).
  // The same for the moving goal and the gap-speed reference (moving_goal_of and the resume
  // check read a missing key as the paper's static goal and the absolute speed).
  if (training_actuation(o) != hlmpc::Actuation::paper) {
    j["mpc"] = std::string(hlmpc::to_string(training_actuation(o)));
  }
  if (training_moving_goal(o)) j["goal"] = hlmpc::name_of(Goal::moving);
  if (p.speed_from_gap) j["speed_reference"] = hlmpc::name_of(SpeedReference::gap);
  if (training_plant(o) != hlmpc::PlantKind::ideal) j["plant"] = hlmpc::name_of(training_plant(o));
  if (o.common.traffic != hlmpc::TrafficModel::paper) {
    j["traffic"] = hlmpc::name_of(o.common.traffic);
    j["drivers"] = hlmpc::name_of(o.common.drivers);
  }
  return j;
}

std::string csv_header(int nz) {
  std::string h =
      "update,curriculum,reward,nominal_outcome,gradient_norm,learning_rate,wall_time_s,rollouts";
  for (int i = 0; i < nz; ++i) h += ",z" + std::to_string(i);
  return h + "\n";
}

// Rows of an earlier run's training.csv, the first `keep` of them.
std::vector<std::string> read_rows(const fs::path& csv, long keep, double& wall) {
  std::vector<std::string> rows;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (static_cast<long>(rows.size()) < keep && std::getline(in, line))
    rows.push_back(line + "\n");
  wall = 0;
  if (!rows.empty()) {
    std::stringstream r(rows.back());
    std::string cell;
    for (int i = 0; i < 7 && std::getline(r, cell, ','); ++i) {
      if (i == 6) wall = std::stod(cell);
    }
  }
  return rows;
}

template <class Sc>
int train(const TrainOptions& o, const typename Sc::Settings& c3, const World* world) {
  // Every rank runs this loop; the rollouts are split over the ranks, rank 0 writes the files.
  const bool root = !world || world->root();
  const hlmpc::LearnerPreset preset = [&] {
    hlmpc::LearnerPreset p = learner_for(o);
    // Fine-tuning keeps the source policy's schedule unless --decision-period says otherwise.
    if (!o.fine_tune_from.empty() && !o.decision_period) {
      p.schedule = read_policy_file(fs::path(o.fine_tune_from) / "policy.json").policy.schedule();
    }
    return p;
  }();
  const std::vector<int> updates =
      parse_updates(o.updates, o.common.method, !o.fine_tune_from.empty(), preset);
  hlmpc::Curriculum<Sc> curriculum = curriculum_for<Sc>(o, updates, c3);
  for (auto& stage : curriculum.stages) set_traffic(o.common, stage.scenario);
  curriculum.validate();
  std::vector<std::string> names;
  for (const auto& s : curriculum.stages) names.push_back(s.name);
  const hlmpc::LayoutKind layout = layout_of(o.common.method);
  const int nz = hlmpc::decision_size(layout);
  const fs::path out(o.out);
  prepare_output_directory(o.out, "--out");

  std::optional<hlmpc::PolicyFile> state;
  long start = 0;
  std::vector<std::string> rows;
  double wall_offset = 0;
  if (!o.resume.empty()) {
    const fs::path dir(o.resume);
    check_input_file((dir / "checkpoint.json").string(), "--resume");
    state.emplace(read_policy_file(dir / "checkpoint.json"));
    if (!state->has_optimiser) {
      throw std::invalid_argument("--resume " + o.resume +
                                  ": checkpoint.json has no optimiser state to continue from");
    }
    const nlohmann::json expected = training_json(o, preset, updates, names, 0);
    for (const auto& [key, value] : expected.items()) {
      if (key == "updates_done" || key == "stage_names") continue;
      // Checkpoints written before decisions were re-decided lack these keys: they decided once.
      const nlohmann::json before_redecisions = key == "decision_period" ? nlohmann::json("once")
                                                : key == "redecision_estimator"
                                                    ? nlohmann::json("output")
                                                : key == "parameter_std" ? nlohmann::json(0.02)
                                                                         : nlohmann::json();
      const nlohmann::json got = state->training.value(key, before_redecisions);
      if (got != expected[key]) {
        throw std::invalid_argument("--resume " + o.resume + ": the checkpoint's " + key + " is " +
                                    got.dump() + ", this run's is " + expected[key].dump());
      }
    }
    // Keys recorded only where they differ from the paper: a checkpoint that has one this run
    // lacks is a mismatch too.
    for (const auto& [key, fallback] : {std::pair<const char*, const char*>{"goal", "static"},
                                        {"speed_reference", "absolute"},
                                        {"plant", "ideal"},
                                        {"traffic", "paper"},
                                        {"drivers", ""}}) {
      const std::string got = state->training.value(key, fallback);
      const std::string want = expected.value(key, fallback);
      if (got != want) {
        throw std::invalid_argument("--resume " + o.resume + ": the checkpoint's " + key + " is " +
                                    got + ", this run's is " + want);
      }
    }
    if (actuation_of(*state) != training_actuation(o)) {
      throw std::invalid_argument(
          "--resume " + o.resume + ": the checkpoint was trained with --mpc " +
          std::string(hlmpc::to_string(actuation_of(*state))) + ", this run's is " +
          std::string(hlmpc::to_string(training_actuation(o))));
    }
    start = state->training.at("updates_done").get<long>();
    rows = read_rows(dir / "training.csv", start, wall_offset);
    if (root)
      std::fprintf(stderr, "resuming %s at update %ld of %ld\n", o.resume.c_str(), start,
                   curriculum.total_updates());
  } else if (!o.fine_tune_from.empty()) {
    const fs::path from = fs::path(o.fine_tune_from) / "policy.json";
    state.emplace(read_policy_file(from));
    if (state->policy.layout() != layout) {
      throw std::invalid_argument("--resume " + o.fine_tune_from + ": its policy has the " +
                                  std::string(hlmpc::to_string(state->policy.layout())) +
                                  " layout, but " + display_name(o.common.method) + " needs " +
                                  std::string(hlmpc::to_string(layout)));
    }
    if (preset.schedule != state->policy.schedule()) {
      if (preset.schedule.frame != state->policy.schedule().frame) {
        throw std::invalid_argument(
            "--decision-period " + std::to_string(preset.schedule.period) + ": " + from.string() +
            " was trained with the " +
            std::string(hlmpc::to_string(state->policy.schedule().frame)) +
            " observation frame, which that period does not use (docs/learning.md)");
      }
      state->policy.set_schedule(preset.schedule);
    }
    if (!state->has_optimiser) {  // a shipped policy: a fresh optimiser
      state->optimiser = hlmpc::Adam(state->policy.network().parameters().size(), preset.adam);
      state->has_optimiser = true;
    }
    if (root)
      std::fprintf(stderr, "fine-tuning %s in SUMO for %ld updates\n", from.c_str(),
                   curriculum.total_updates());
  } else {
    const auto norm = hlmpc::normalisation_for(curriculum, 2000, preset.schedule.frame);
    const double lane_y = Sc(curriculum.stages.front().scenario, 0).ego_start().y;
    auto policy = hlmpc::Policy::create(layout, norm, hlmpc::derive_seed(o.seed, 0x706f6c),
                                        preset.output_map(layout, lane_y));
    policy.set_schedule(preset.schedule);
    const auto np = policy.network().parameters().size();
    state.emplace(hlmpc::PolicyFile{std::move(policy), hlmpc::Adam(np, preset.adam), {}});
  }

  // Every stage shares one MPC: the scenarios' road bounds are the same across curricula.
  const hlmpc::MpcProblem<Car> problem(
      Car{}, hlmpc::mpc_settings_for<Sc, Car>(
                 curriculum.stages.front().scenario,
                 hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, training_actuation(o))));
  hlmpc::TrainerOptions to = preset.trainer;
  to.seed = o.seed;
  to.threads = threads_for(o.common.sim, o.threads);
  to.episode.moving_goal = training_moving_goal(o);
  to.episode.plant = hlmpc::PlantSettings::of(training_plant(o));
  to.episode.predict_dead_time = true;  // as set_world: the MPC knows the plant's dead time
#if HLMPC_HAVE_MPI
  if (world && world->size() > 1) {
    if (state->policy.schedule().redecides()) {
      throw std::invalid_argument(
          "re-deciding training runs in one process (docs/distributed.md): under mpirun, give "
          "--decision-period once, or run without mpirun");
    }
    to.exchange = hlmpc::distributed::rollout_exchange(*world);
  }
#endif
  return with_solver(o.common, problem, [&](const auto& solver) {
    hlmpc::Trainer<Sc, std::decay_t<decltype(solver)>> trainer(solver, to);

    bool plot_ok = true;
    auto save = [&](long done) {
      if (!root) return;
      std::string csv = csv_header(nz);
      for (const auto& r : rows) csv += r;
      hlmpc::write_file_atomically(out / "training.csv", csv);  // first: it may run ahead
      state->training = training_json(o, preset, updates, names, done);
      write_policy_file(out / "checkpoint.json", *state);
      if (o.plot)
        plot_ok =
            run_plot_script("plot_training.py", {"--out", (out / "rewards.png").string(), o.out});
    };

    const long total = curriculum.total_updates();
    ProgressLine progress("update", "updates");
    double smoothed = NAN;
    const auto t0 = std::chrono::steady_clock::now();
    for (long u = start; u < total; ++u) {
      const int si = curriculum.stage_at(u);
      const auto rec =
          trainer.update(state->policy, state->optimiser, curriculum.stages[si], u, si);
#if HLMPC_HAVE_MPI
      if (world && world->size() > 1) hlmpc::distributed::synchronise(*world, state->policy);
#endif
      smoothed = std::isnan(smoothed) ? rec.reward : 0.8 * smoothed + 0.2 * rec.reward;
      const double wall =
          wall_offset +
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::ostringstream row;
      row << u << "," << names[si] << "," << cell(rec.reward) << ","
          << hlmpc::to_string(rec.outcome) << "," << cell(rec.gradient_norm) << ","
          << cell(rec.learning_rate) << "," << cell(wall) << "," << rec.rollouts;
      for (int i = 0; i < rec.z.size(); ++i) row << "," << cell(rec.z(i));
      rows.push_back(row.str() + "\n");
      const long done = u + 1;
      const bool stage_end = done == total || curriculum.stage_at(done) != si;
      if (done % o.checkpoint_every == 0 || stage_end) save(done);
      if (!root) continue;
      if (stage_end) {
        write_policy_file(out / ("policy_" + names[si] + ".json"), *state);
      }
      progress.update(static_cast<int>(done), static_cast<int>(total));
      if (!::isatty(2) && (done % 25 == 0 || done == total)) {
        std::fprintf(stderr, "  %s, smoothed reward %.2f\n", names[si].c_str(), smoothed);
      }
    }
    if (start >= total) save(total);
    if (!root) return 0;
    write_policy_file(out / "policy.json", *state);
    std::printf("%s: %ld updates, final smoothed reward %.2f; wrote %s/policy.json\n",
                display_name(o.common.method).c_str(), total, smoothed, o.out.c_str());
    if (o.plot) return plot_ok ? 0 : 3;
    std::printf(
        "plot: /usr/bin/python3 scripts/plot_training.py --out %s/rewards.png %s (or run "
        "with --plot)\n",
        o.out.c_str(), o.out.c_str());
    return 0;
  });
}
}  // namespace programs::train_program

int programs::train_main(int argc, char** argv) {
  using namespace train_program;
  programs::CommandLine cli{
      "Train the high-level policy over a curriculum (finite-difference policy gradient)."};
  TrainOptions o;
  add_choice(cli, "--method", o.common.method,
             "mpc-crl, mpc-rl or mpc-se3-crl (mpc-he has no policy to train)")
      .required()
      .default_text("");
  cli.add("--seed", o.seed, "training seed").show_default();
  cli.add("--updates", o.updates,
          "updates per stage: a,b,c for mpc-crl and mpc-se3-crl, n for mpc-rl (hlmpc: "
          "20,60,120 and 200; paper: 100,100,100 and 300)");
  cli.add("--threads", o.threads, "rollout threads (0: one per hardware thread)")
      .range(0, 1024)
      .show_default();
  cli.add("--resume", o.resume, "continue the run in DIR from DIR/checkpoint.json");
  cli.add("--out", o.out, "output directory (default: the --resume directory)");
  add_scenario_option(cli, o.common);
  add_simulator_options(cli, o.common);
  cli.add("--checkpoint-every", o.checkpoint_every, "updates between checkpoints")
      .range(1, 1000000)
      .show_default();
  cli.add("--max-iterations", o.common.max_iterations, "MPC iteration cap per solve")
      .range(1, 100000)
      .show_default();
  add_choice(cli, "--preset", o.preset,
             "learner: hlmpc (the default, docs/learning.md) or paper (spec §5 exactly: one "
             "scenario, 13 one-sided unit perturbations of z, 100/100/100, Adam 3e-4)");
  add_solver_option(cli, o.common);
  add_mpc_option(cli, o.common);
  // Overrides of the preset's values, for ablations.
  cli.add_flag(
      "--central", [&o] { o.central = true; },
      "central differences (coordinate estimator: 27 rollouts per scenario)");
  cli.add_function<int>(
         "--scenarios-per-update", [&o](int v) { o.scenarios_per_update = v; },
         "average the gradient over this many scenarios (paper 1, hlmpc 8)")
      .range(1, 1000);
  add_override(cli, "--estimator", o.estimator,
               "coordinate (Eq. 12, the paper) or antithetic (random direction pairs, hlmpc)");
  add_override(cli, "--perturb", o.perturb,
               "perturb the decision z (paper) or the network output (hlmpc: each entry's "
               "natural scale)");
  cli.add_function<int>(
         "--directions", [&o](int v) { o.directions = v; },
         "antithetic direction pairs per scenario (hlmpc 3)")
      .range(1, 1000);
  cli.add_function<double>(
         "--perturbation-std", [&o](double v) { o.perturbation_std = v; },
         "perturbation size: eps_j ~ N(0, std^2) (paper 1) or sigma of the directions (hlmpc 0.5)")
      .positive();
  add_override(cli, "--rank-shaping", o.rank_shaping_switch,
               "centred ranks of an update's rewards instead of the rewards: on (hlmpc) or off "
               "(paper)");
  add_override(cli, "--output-map", o.output_map,
               "paper (affine, absolute) or relative (hlmpc: from the gap and the ego lane, log "
               "weights)");
  cli.add_function<double>(
         "--learning-rate", [&o](double v) { o.learning_rate = v; },
         "Adam's initial learning rate (paper 3e-4, hlmpc 1e-3)")
      .positive();
  cli.add_function<int>(
         "--decay-every", [&o](int v) { o.decay_every = v; },
         "learning rate x 0.96 every this many updates (paper 32, hlmpc 10)")
      .range(1, 1000000);
  cli.add_function<std::string>(
         "--decision-period",
         [&o](const std::string& v) {
           o.decision_period = DecisionPeriod::parse(v, "--decision-period");
         },
         "seconds between the policy's decisions during an episode, or once (z held from t = 0, "
         "the paper; docs/learning.md)")
      .check([](const std::string& v) {
        try {
          DecisionPeriod::parse(v, "--decision-period");
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
        return std::string();
      });
  add_override(cli, "--redecision-estimator", o.redecision_estimator,
               "re-deciding policies: output (noise on the network's output, a fresh direction "
               "at every decision, through each decision's tape), output-held (one direction held "
               "over the episode), parameter (one perturbation of the weights per rollout, ES "
               "style) or branch (each pair perturbs one decision of the nominal rollout's)");
  add_override(cli, "--speed-reference", o.speed_reference,
               "re-deciding policies: v_x,ref absolute (6 + 3 y m/s) or from the gap's speed at "
               "the decision (gap: v^c + 3 y)");
  cli.add_function<double>(
         "--parameter-std", [&o](double v) { o.parameter_std = v; },
         "--redecision-estimator parameter: the noise on the weights (0.02)")
      .positive();
  cli.add_flag("--plot", o.plot,
               "draw the reward curves (Fig. 2) into DIR/rewards.png at each checkpoint and at "
               "the end (needs Python with matplotlib)");
  cli.footer("Example: hlmpc-train --method mpc-crl --seed 1 --out runs/crl --plot\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  if (o.common.method == Method::he) {
    std::cerr << "hlmpc-train: --method mpc-he has no policy to train (use mpc-crl, mpc-rl or "
                 "mpc-se3-crl)\n";
    return 2;
  }
  if (o.rank_shaping_switch) o.rank_shaping = *o.rank_shaping_switch == Switch::on;
  if (o.common.sim == Simulator::sumo) {
    if (o.resume.empty()) {
      std::cerr << "hlmpc-train: --sim sumo fine-tunes a trained policy: give --resume DIR (a "
                   "finished run of hlmpc-train)\n";
      return 2;
    }
    o.fine_tune_from = o.resume;
    if (o.out.empty()) o.out = (fs::path(o.resume) / "sumo").string();
    // A killed fine-tuning run continues from its own checkpoint.
    o.resume = fs::exists(fs::path(o.out) / "checkpoint.json") ? o.out : "";
  }
  if (o.out.empty()) o.out = o.resume;
  if (o.out.empty()) {
    std::cerr << "hlmpc-train: --out DIR is required (or --resume DIR)\n";
    return 2;
  }
  std::unique_ptr<World> world;
  try {
    world = start_world(argc, argv);
    // The last curriculum's scenario (o.common.curriculum stays 3), on --road for SUMO.
    return with_scenario(o.common, [&](auto* tag, const auto& c3) {
      return train<std::remove_pointer_t<decltype(tag)>>(o, c3, world.get());
    });
  } catch (const std::exception& e) {
    std::cerr << "\nhlmpc-train: " << e.what() << "\n";
    end_world_after_error(world.get(), 2);
    return 2;
  }
}
