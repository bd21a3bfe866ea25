/// @file
/// Episodic finite-difference policy-gradient training through the closed-loop MPC (Algorithm 1,
/// Eq. 11-12): per update, sampled scenarios, the nominal rollout and perturbed rollouts on each
/// (one per entry of z as in the paper, or antithetic random directions), in parallel threads.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/core/parallel.hpp"
#include "hlmpc/core/random.hpp"
#include "hlmpc/learning/adam.hpp"
#include "hlmpc/learning/curriculum.hpp"
#include "hlmpc/learning/finite_difference.hpp"
#include "hlmpc/learning/policy.hpp"

namespace hlmpc {

/// How the trainer estimates dR/dz (or dR/dy).
enum class GradientEstimator {
  coordinate,  ///< Eq. 12: one perturbation `eps_j e_j` per entry (two with central differences)
  antithetic   ///< `directions` random Gaussian directions, each evaluated at +sigma and -sigma
};

/// Where the perturbations are applied.
enum class PerturbationSpace {
  decision,  ///< to z itself (the paper: unit steps in z's own units)
  output     ///< to the network's output y, i.e. in each entry's natural scale (the output map's)
};

/// Options of the trainer. The defaults are the paper's update (`paper()`); `hlmpc_default()` is
/// the stronger learner that hlmpc-train uses by default (docs/learning.md, docs/results.md).
struct TrainerOptions {
  std::uint64_t seed = 1;  ///< names every scenario and perturbation of the run
  int threads = 0;         ///< rollout threads; 0: one per hardware thread
  GradientEstimator estimator = GradientEstimator::coordinate;  ///< how dR/dz is estimated
  PerturbationSpace space = PerturbationSpace::decision;        ///< where it perturbs
  bool central_differences = false;  ///< coordinate: (R(z + e) - R(z - e)) / 2e instead of Eq. 12
  int directions = 4;                ///< antithetic: direction pairs per scenario
  int scenarios_per_update = 1;      ///< gradient averaged over this many scenarios
  double perturbation_std = 1.0;     ///< coordinate: eps_j ~ N(0, std^2); antithetic: sigma
  /// Replace the rewards of an update's rollouts by their centred ranks (over all of the
  /// update's rollouts) before differencing.
  bool rank_shaping = false;
  /// When the reward needs no episode (R_DV), still run the nominal rollout, for the log's
  /// outcome (the perturbed ones are skipped: they cannot change the reward).
  bool nominal_rollout_always = true;
  EpisodeOptions episode;  ///< per-rollout options
  /// Spreads an update's rollouts over processes (hlmpc/distributed/): called with the number
  /// of rollouts, a function that runs rollouts [begin, end) into `summaries` (in this
  /// process's threads), and `summaries` itself, which it must leave complete on return. Empty:
  /// every rollout runs here.
  std::function<void(std::size_t count,
                     const std::function<void(std::size_t begin, std::size_t end)>& run,
                     std::vector<RewardContext::EpisodeSummary>& summaries)>
      exchange;

  /// Spec §5's update exactly: one scenario, 13 one-sided perturbations eps_j ~ N(0, 1) of z.
  static TrainerOptions paper() { return {}; }

  /// hlmpc's default: 8 scenarios per update, 3 antithetic direction pairs each in the network's
  /// output space (sigma 0.5, the output map's natural scale), rewards shaped by centred ranks.
  static TrainerOptions hlmpc_default() {
    TrainerOptions o;
    o.estimator = GradientEstimator::antithetic;
    o.space = PerturbationSpace::output;
    o.directions = 3;
    o.scenarios_per_update = 8;
    o.perturbation_std = 0.5;
    o.rank_shaping = true;
    return o;
  }

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(threads >= 0, "threads", threads, "must be non-negative");
    detail::require(scenarios_per_update >= 1, "scenarios_per_update", scenarios_per_update,
                    "must be at least 1");
    detail::require(directions >= 1, "directions", directions, "must be at least 1");
    detail::require(std::isfinite(perturbation_std) && perturbation_std > 0, "perturbation_std",
                    perturbation_std, "must be positive");
    detail::require(!(central_differences && estimator == GradientEstimator::antithetic),
                    "central_differences", 1, "applies to the coordinate estimator only");
  }
};

/// What one update did.
struct UpdateRecord {
  long update = 0;                     ///< 0-based index over the whole curriculum
  int stage = 0;                       ///< curriculum stage index
  double reward = 0;                   ///< nominal R(z) (mean over the update's scenarios)
  Outcome outcome = Outcome::timeout;  ///< nominal outcome of the first scenario (if rolled out)
  double gradient_norm = 0;            ///< |dR/dtheta| before clipping
  double learning_rate = 0;            ///< the step's learning rate
  int rollouts = 0;                    ///< closed-loop episodes run
  Eigen::VectorXd z;                   ///< nominal decision of the first scenario
};

/// The trainer for scenario type Sc and solver S (one copy of the solver per thread).
template <Scenario Sc, Solver S>
class Trainer {
 public:
  using Model = typename S::Model;  ///< the vehicle model

  /// A trainer whose rollouts use copies of `solver`.
  Trainer(const S& solver, TrainerOptions options) : options_(options) {
    options_.validate();
    const int t = worker_count(options_.threads, 64);
    for (int i = 0; i < t; ++i) workers_.push_back(std::make_unique<Worker>(solver));
  }

  /// The scenario seed of scenario k of update u.
  std::uint64_t scenario_seed(long u, int k) const {
    return derive_seed(derive_seed(options_.seed, static_cast<std::uint64_t>(u)), 2 * k);
  }

  /// One update of `policy` (and `optimiser`) on `stage`, as update number u of the run. The
  /// result depends only on the seed, u, the stage and the policy, not on the thread count.
  UpdateRecord update(Policy& policy, Adam& optimiser, const TrainingStage<Sc>& stage, long u,
                      int stage_index = 0) {
    UpdateRecord rec;
    rec.update = u;
    rec.stage = stage_index;
    const int n = decision_size(policy.layout());
    const int k_count = options_.scenarios_per_update;
    const bool in_output = options_.space == PerturbationSpace::output;
    const bool antithetic = options_.estimator == GradientEstimator::antithetic;
    struct Sample {
      std::uint64_t seed;
      Observation obs;
      Mlp::Tape tape;
      Eigen::VectorXd eps;                     // coordinate: the step sizes
      Eigen::MatrixXd directions;              // antithetic: the directions
      std::vector<Eigen::VectorXd> perturbed;  // the points, in the perturbed space
      std::vector<Eigen::VectorXd> points;     // the same points as decision vectors
    };
    std::vector<Sample> samples(k_count);
    struct Task {
      int sample;
      int point;
    };
    std::vector<Task> tasks;
    for (int k = 0; k < k_count; ++k) {
      Sample& s = samples[k];
      s.seed = scenario_seed(u, k);
      const Sc sc(stage.scenario, s.seed);
      s.obs = observe(sc, sc.ego_start());
      const Eigen::VectorXd z = policy.decide(s.obs, s.tape);
      const Eigen::VectorXd base = in_output ? Policy::output(s.tape) : z;
      Random r(derive_seed(derive_seed(options_.seed, static_cast<std::uint64_t>(u)), 2 * k + 1));
      if (antithetic) {
        s.directions = random_directions(n, options_.directions, r);
        s.perturbed = antithetic_points(base, s.directions, options_.perturbation_std);
      } else {
        s.eps = perturbation_sizes(n, r, options_.perturbation_std);
        s.perturbed = finite_difference_points(base, s.eps, options_.central_differences);
      }
      for (const auto& p : s.perturbed) {
        s.points.push_back(in_output ? policy.output_map().apply(p, s.obs) : p);
      }
      // Without an episode in the reward, perturbed rollouts cannot change it: run the nominal
      // one only (for the log).
      const int rollouts = stage.reward.needs_episode        ? static_cast<int>(s.points.size())
                           : options_.nominal_rollout_always ? 1
                                                             : 0;
      for (int p = 0; p < rollouts; ++p) tasks.push_back({k, p});
    }
    std::vector<RewardContext::EpisodeSummary> summaries(tasks.size());
    const auto run = [&](std::size_t begin, std::size_t end) {
      run_parallel(end - begin, [&](Worker& w, std::size_t j) {
        const std::size_t i = begin + j;
        const Sample& s = samples[tasks[i].sample];
        summaries[i] = rollout(w, stage, s.seed, s.points[tasks[i].point], policy.layout());
      });
    };
    if (options_.exchange) {
      options_.exchange(tasks.size(), run, summaries);
    } else {
      run(0, tasks.size());
    }
    rec.rollouts = static_cast<int>(tasks.size());

    // Rewards of every point of every sample, in order.
    std::vector<std::vector<double>> rewards(k_count);
    std::size_t task = 0;
    double reward_sum = 0;
    const Eigen::Vector2d bounds = lateral_bounds(stage);
    for (int k = 0; k < k_count; ++k) {
      const Sample& s = samples[k];
      for (std::size_t p = 0; p < s.points.size(); ++p) {
        const bool have = task < tasks.size() && tasks[task].sample == k &&
                          tasks[task].point == static_cast<int>(p);
        const RewardContext::EpisodeSummary* ep = have ? &summaries[task] : nullptr;
        if (have) ++task;
        const RewardContext ctx{s.points[p], policy.layout(), s.obs, bounds, ep};
        rewards[k].push_back(stage.reward.evaluate(ctx));
        if (p == 0 && k == 0 && ep != nullptr) rec.outcome = ep->outcome;
      }
      reward_sum += rewards[k][0];
    }
    if (options_.rank_shaping) rewards = shaped(rewards);

    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(policy.network().parameters().size());
    for (int k = 0; k < k_count; ++k) {
      const Sample& s = samples[k];
      const Eigen::VectorXd g =
          antithetic ? antithetic_gradient(s.directions, options_.perturbation_std, rewards[k])
                     : finite_difference_gradient(s.eps, rewards[k], options_.central_differences);
      gradient +=
          (in_output ? policy.output_gradient(s.tape, g) : policy.gradient(s.tape, g)) / k_count;
    }
    rec.reward = reward_sum / k_count;
    rec.z = samples[0].points[0];
    rec.learning_rate = optimiser.learning_rate();
    rec.gradient_norm = optimiser.ascend(policy.network().parameters(), gradient);
    return rec;
  }

 private:
  struct Worker {
    S solver;
    MpcController<S> controller;
    explicit Worker(const S& prototype) : solver(prototype), controller(solver) {}
  };

  // Centred ranks over all rewards of the update, returned in the same nesting.
  static std::vector<std::vector<double>> shaped(const std::vector<std::vector<double>>& r) {
    std::vector<double> flat;
    for (const auto& v : r) flat.insert(flat.end(), v.begin(), v.end());
    const std::vector<double> ranks = centred_ranks(flat);
    std::vector<std::vector<double>> out(r.size());
    std::size_t i = 0;
    for (std::size_t k = 0; k < r.size(); ++k) {
      for (std::size_t p = 0; p < r[k].size(); ++p) out[k].push_back(ranks[i++]);
    }
    return out;
  }

  Eigen::Vector2d lateral_bounds(const TrainingStage<Sc>& stage) const {
    return Sc(stage.scenario, 0).lateral_bounds();
  }

  RewardContext::EpisodeSummary rollout(Worker& w, const TrainingStage<Sc>& stage,
                                        std::uint64_t seed, const Eigen::VectorXd& z,
                                        LayoutKind layout) {
    Sc sc(stage.scenario, seed);
    const auto& settings = w.solver.problem().settings();
    const TrackingTerm<Model> tracking = layout == LayoutKind::augmented
                                             ? AugmentedLayout::tracking<Model>(z, settings)
                                             : Se3Layout::tracking<Model>(z, settings);
    const Episode<Model> ep = run_episode(sc, w.controller, tracking, options_.episode);
    return {ep.outcome, ep.merged, ep.collision_speed_sq, ep.duration};
  }

  template <class F>
  void run_parallel(std::size_t count, F&& f) {
    const int used = static_cast<int>(std::min(workers_.size(), std::max<std::size_t>(count, 1)));
    parallel_for(count, used, [&](int w, std::size_t i) { f(*workers_[w], i); });
  }

  TrainerOptions options_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace hlmpc
