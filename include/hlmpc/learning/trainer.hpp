/// @file
/// Episodic finite-difference policy-gradient training through the closed-loop MPC (Algorithm 1,
/// Eq. 11-12): per update, sampled scenarios, the nominal rollout and perturbed rollouts on each
/// (one per entry of z as in the paper, or antithetic random directions), in parallel threads.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "hlmpc/closed_loop/controller_pool.hpp"
#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/core/name_table.hpp"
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

/// How the trainer estimates the gradient when the policy re-decides during the episode
/// (DecisionSchedule::redecides) and the reward needs the episode. Each runs antithetic pairs of
/// rollouts per scenario, `directions` pairs, and difference their (rank-shaped) rewards.
enum class RedecisionEstimator {
  /// Gaussian noise on the network's output at every decision, a fresh direction per decision
  /// and the sign shared by the pair; the gradient is the likelihood-ratio form through each
  /// decision's own tape, `sum_i J_i' d_i / sigma` per rollout (with one decision it is the
  /// once-per-episode output-space estimate).
  output,
  /// As `output`, but one direction held over all decisions of a rollout (`d_i = d`): the
  /// noise of the once-per-episode estimator, applied at every decision. Not an unbiased
  /// likelihood-ratio estimate once the decisions differ, but lower in variance.
  output_held,
  /// One perturbation of the network's parameters per rollout, held over the episode (ES/ARS
  /// style): `theta +- parameter_std eps`.
  parameter,
  /// Each pair perturbs the output of one decision only, `y_i + s sigma d` at a decision `i`
  /// drawn uniformly from those of the scenario's nominal rollout; every other decision is the
  /// policy's own. The pair's two rollouts are the nominal one up to decision i (the simulation
  /// is deterministic), so they branch there, share that decision's tape, and their difference
  /// measures what changing that one decision does when the policy reacts to it afterwards.
  /// The gradient is `n J_i' d (r+ - r-) / 2 sigma`, n the nominal rollout's decision count:
  /// unbiased for the sum over decisions, without the other decisions' noise in it.
  branch
};

/// The estimators' names: "coordinate" and "antithetic".
constexpr NameTable<GradientEstimator, 2> name_table(std::type_identity<GradientEstimator>) {
  return {{{{GradientEstimator::coordinate, "coordinate"},
            {GradientEstimator::antithetic, "antithetic"}}}};
}

/// The perturbation spaces' names: "decision" and "output".
constexpr NameTable<PerturbationSpace, 2> name_table(std::type_identity<PerturbationSpace>) {
  return {{{{PerturbationSpace::decision, "decision"}, {PerturbationSpace::output, "output"}}}};
}

/// The re-deciding estimators' names: "output", "output-held", "parameter" and "branch".
constexpr NameTable<RedecisionEstimator, 4> name_table(std::type_identity<RedecisionEstimator>) {
  return {{{{RedecisionEstimator::output, "output"},
            {RedecisionEstimator::output_held, "output-held"},
            {RedecisionEstimator::parameter, "parameter"},
            {RedecisionEstimator::branch, "branch"}}}};
}

/// Options of the trainer. The defaults are the paper's update (`paper()`); `hlmpc_default()` is
/// the stronger learner that hlmpc-train uses by default (docs/learning.md,
/// docs/experiments/results-log.md).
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
  /// Re-deciding policies: the estimator of stages whose reward needs the episode.
  RedecisionEstimator redecision_estimator = RedecisionEstimator::output;
  double parameter_std = 0.02;  ///< RedecisionEstimator::parameter: the noise on theta
  /// Per-rollout options; the decision period comes from the policy's schedule.
  EpisodeOptions episode;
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
    detail::require(std::isfinite(parameter_std) && parameter_std > 0, "parameter_std",
                    parameter_std, "must be positive");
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
  Trainer(const S& solver, TrainerOptions options)
      : options_((options.validate(), options)),
        pool_(solver, worker_count(options_.threads, 64)) {}

  /// The scenario seed of scenario k of update u.
  std::uint64_t scenario_seed(long u, int k) const {
    return derive_seed(derive_seed(options_.seed, static_cast<std::uint64_t>(u)), 2 * k);
  }

  /// One update of `policy` (and `optimiser`) on `stage`, as update number u of the run. The
  /// result depends only on the seed, u, the stage and the policy, not on the thread count.
  UpdateRecord update(Policy& policy, Adam& optimiser, const TrainingStage<Sc>& stage, long u,
                      int stage_index = 0) {
    // A reward that needs no episode (R_DV) sees only the decision at t = 0: the
    // once-per-episode update is then exact for a re-deciding policy too.
    if (policy.schedule().redecides() && stage.reward.needs_episode) {
      return redecision_update(policy, optimiser, stage, u, stage_index);
    }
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
      run_parallel(end - begin, [&](MpcController<S>& w, std::size_t j) {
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

  /// One update of a policy that re-decides during the episode (RedecisionEstimator): per
  /// scenario the nominal rollout (for the log and the ranks) and `directions` antithetic pairs.
  UpdateRecord redecision_update(Policy& policy, Adam& optimiser, const TrainingStage<Sc>& stage,
                                 long u, int stage_index = 0) {
    detail::require(!options_.exchange, "exchange", 1,
                    "re-deciding training runs in one process (its rollouts' scores do not "
                    "travel between ranks yet)");
    UpdateRecord rec;
    rec.update = u;
    rec.stage = stage_index;
    const int k_count = options_.scenarios_per_update;
    const int pairs = options_.directions;
    const int per_sample = 1 + 2 * pairs;  // nominal, then + and - of each pair
    const bool branching = options_.redecision_estimator == RedecisionEstimator::branch;
    const std::uint64_t update_seed = derive_seed(options_.seed, static_cast<std::uint64_t>(u));
    std::vector<RedecisionRollout> results(static_cast<std::size_t>(k_count) * per_sample);
    const auto perturbation = [&](int k, int p) {
      const int pair = p == 0 ? 0 : (p - 1) % pairs;
      const double sign = p == 0 ? 0.0 : p <= pairs ? 1.0 : -1.0;
      return Perturbation{derive_seed(derive_seed(update_seed, 2 * k + 1), pair), sign};
    };
    const auto run = [&](std::size_t count, auto&& index_of) {
      run_parallel(count, [&](MpcController<S>& w, std::size_t j) {
        const std::size_t i = index_of(j);
        const int k = static_cast<int>(i) / per_sample, p = static_cast<int>(i) % per_sample;
        Perturbation at = perturbation(k, p);
        if (branching && p != 0) {
          at.decisions = results[static_cast<std::size_t>(k) * per_sample].decisions;
          at.only = branch_decision(at.noise, at.decisions);
        }
        results[i] = redecision_rollout(w, stage, scenario_seed(u, k), policy, at);
      });
    };
    if (branching) {
      // The nominal rollouts first: each pair perturbs a decision its nominal rollout reached.
      run(k_count, [&](std::size_t k) { return k * per_sample; });
      run(static_cast<std::size_t>(k_count) * (per_sample - 1), [&](std::size_t j) {
        return (j / (per_sample - 1)) * per_sample + 1 + j % (per_sample - 1);
      });
    } else {
      run(results.size(), [](std::size_t i) { return i; });
    }
    rec.rollouts = static_cast<int>(results.size());

    std::vector<std::vector<double>> rewards(k_count);
    double reward_sum = 0;
    const Eigen::Vector2d bounds = lateral_bounds(stage);
    for (int k = 0; k < k_count; ++k) {
      for (int p = 0; p < per_sample; ++p) {
        const RedecisionRollout& r = results[static_cast<std::size_t>(k) * per_sample + p];
        const RewardContext ctx{r.first_z, policy.layout(), r.observation, bounds, &r.summary};
        rewards[k].push_back(stage.reward.evaluate(ctx));
      }
      reward_sum += rewards[k][0];
    }
    rec.outcome = results[0].summary.outcome;
    if (options_.rank_shaping) rewards = shaped(rewards);
    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(policy.network().parameters().size());
    for (int k = 0; k < k_count; ++k) {
      for (int p = 1; p < per_sample; ++p) {
        const double sign = p <= pairs ? 1.0 : -1.0;
        gradient +=
            (sign * rewards[k][p]) * results[static_cast<std::size_t>(k) * per_sample + p].score;
      }
    }
    gradient /= 2.0 * pairs * k_count;
    rec.reward = reward_sum / k_count;
    rec.z = results[0].first_z;
    rec.learning_rate = optimiser.learning_rate();
    rec.gradient_norm = optimiser.ascend(policy.network().parameters(), gradient);
    return rec;
  }

 private:
  // What a re-deciding rollout returns: its summary, the score (d log-density / d theta of its
  // noise, up to the 1/sigma the estimate needs: see RedecisionEstimator), the first decision.
  struct RedecisionRollout {
    RewardContext::EpisodeSummary summary{};
    Eigen::VectorXd score;
    Eigen::VectorXd first_z;
    Observation observation = Observation::Zero();
    int decisions = 0;  // decisions taken in the episode
  };

  // The noise of one rollout: its stream, the pair's sign (0: the nominal rollout) and, for
  // RedecisionEstimator::branch, the one decision perturbed of the nominal rollout's count.
  struct Perturbation {
    std::uint64_t noise = 0;
    double sign = 0;
    int only = -1;  // -1: every decision
    int decisions = 1;
  };

  // The decision a branching pair perturbs: uniform over the nominal rollout's `decisions`.
  static int branch_decision(std::uint64_t noise, int decisions) {
    Random r(derive_seed(noise, ~std::uint64_t{0}));
    return std::min(decisions - 1, static_cast<int>(r.uniform() * decisions));
  }

  RedecisionRollout redecision_rollout(MpcController<S>& w, const TrainingStage<Sc>& stage,
                                       std::uint64_t seed, const Policy& policy,
                                       const Perturbation& perturbation) {
    const std::uint64_t noise = perturbation.noise;
    const double sign = perturbation.sign;
    Sc sc(stage.scenario, seed);
    const auto& settings = w.solver().problem().settings();
    const bool in_parameters = options_.redecision_estimator == RedecisionEstimator::parameter;
    RedecisionRollout out;
    out.observation = observe(sc, sc.ego_start());
    out.score = Eigen::VectorXd::Zero(policy.network().parameters().size());
    std::optional<Policy> perturbed;
    if (in_parameters && sign != 0) {
      Random r(noise);
      for (Eigen::Index j = 0; j < out.score.size(); ++j) out.score(j) = r.normal();
      perturbed.emplace(policy);
      perturbed->network().parameters() += sign * options_.parameter_std * out.score;
      out.score /= options_.parameter_std;
    }
    const Policy& acting = perturbed ? *perturbed : policy;
    const int n = decision_size(policy.layout());
    const double sigma = options_.perturbation_std;
    std::uint64_t decision = 0;
    Mlp::Tape tape;
    auto decide = [&](const Observation& o, double t) {
      Eigen::VectorXd z = acting.decide(o, t, tape);
      const bool perturbed_here =
          perturbation.only < 0 || perturbation.only == static_cast<int>(decision);
      if (!in_parameters && sign != 0 && perturbed_here) {
        const bool held = options_.redecision_estimator == RedecisionEstimator::output_held;
        Random r(derive_seed(noise, held ? 0 : decision));
        Eigen::VectorXd d(n);
        for (int j = 0; j < n; ++j) d(j) = r.normal();
        z = policy.output_map().apply(Policy::output(tape) + sign * sigma * d, o, t);
        if (perturbation.only < 0) {
          out.score += policy.output_gradient(tape, d) / sigma;
        } else {
          out.score += policy.output_gradient(tape, d) * (perturbation.decisions / sigma);
        }
      }
      if (decision++ == 0) out.first_z = z;
      return policy.layout() == LayoutKind::augmented
                 ? decision_tracking<AugmentedLayout, Model>(z, settings, t)
                 : decision_tracking<Se3Layout, Model>(z, settings, t);
    };
    EpisodeOptions eo = options_.episode;
    eo.decision_period = policy.schedule().period;
    const Episode<Model> ep = run_episode(sc, w, decide, eo);
    out.summary = {ep.outcome, ep.merged, ep.collision_speed_sq, ep.duration};
    out.decisions = static_cast<int>(decision);
    return out;
  }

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

  RewardContext::EpisodeSummary rollout(MpcController<S>& w, const TrainingStage<Sc>& stage,
                                        std::uint64_t seed, const Eigen::VectorXd& z,
                                        LayoutKind layout) {
    Sc sc(stage.scenario, seed);
    const auto& settings = w.solver().problem().settings();
    const TrackingTerm<Model> tracking = layout == LayoutKind::augmented
                                             ? AugmentedLayout::tracking<Model>(z, settings)
                                             : Se3Layout::tracking<Model>(z, settings);
    const Episode<Model> ep = run_episode(sc, w, tracking, options_.episode);
    return {ep.outcome, ep.merged, ep.collision_speed_sq, ep.duration};
  }

  template <class F>
  void run_parallel(std::size_t count, F&& f) {
    pool_.for_each(count, f);
  }

  TrainerOptions options_;
  ControllerPool<S> pool_;  // the rollouts' controllers, one per thread
};

}  // namespace hlmpc
