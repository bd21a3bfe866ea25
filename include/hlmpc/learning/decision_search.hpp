/// @file
/// The per-scenario decision search: for one scenario (its seed fixes the future traffic), the
/// cross-entropy method looks for a decision vector z whose closed-loop episode succeeds. It
/// answers "is it my policy or my MPC?": a scenario for which no z is found within the budget is
/// beyond this MPC and decision structure; one for which a z is found and the policy fails is the
/// policy's. The search has hindsight (it replays the same traffic), so its rate bounds what a
/// policy that sees only the initial observation can reach.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <numeric>
#include <vector>

#include "hlmpc/closed_loop/controller_pool.hpp"
#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/closed_loop/evaluation.hpp"
#include "hlmpc/core/parallel.hpp"
#include "hlmpc/core/random.hpp"
#include "hlmpc/learning/policy.hpp"
#include "hlmpc/learning/rewards.hpp"

namespace hlmpc {

/// Options of the search. It samples in the space of an output map's input y (by default
/// OutputMap::relative: positions from the gap and the ego lane, weights on a log scale), so one
/// standard deviation is each entry's natural range.
struct DecisionSearchOptions {
  int population = 32;              ///< episodes per generation
  int budget = 192;                 ///< episodes per scenario at most (6 generations of 32)
  double elite_fraction = 1.0 / 6;  ///< share of a generation that moves the distribution
  double smoothing = 0.7;           ///< new = smoothing x elite statistics + (1 - smoothing) x old
  double initial_std = 1.0;         ///< in y units
  double min_std = 0.05;            ///< floor of the sampling standard deviation
  double collision_weight = 2.0;    ///< c_c of the R_LC that ranks failed episodes

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(population >= 2, "population", population, "must be at least 2");
    detail::require(budget >= 1, "budget", budget, "must be at least 1");
    detail::require(elite_fraction > 0 && elite_fraction <= 1, "elite_fraction", elite_fraction,
                    "must be in (0, 1]");
    detail::require(smoothing > 0 && smoothing <= 1, "smoothing", smoothing, "must be in (0, 1]");
    detail::require(std::isfinite(initial_std) && initial_std > 0, "initial_std", initial_std,
                    "must be positive");
    detail::require(std::isfinite(min_std) && min_std > 0, "min_std", min_std, "must be positive");
    detail::require(std::isfinite(collision_weight) && collision_weight >= 0, "collision_weight",
                    collision_weight, "must be non-negative");
  }
};

/// What the search found for one scenario.
struct DecisionSearchResult {
  bool found = false;              ///< a successful z was found
  int episodes = 0;                ///< episodes run (up to and including the first success)
  Eigen::VectorXd z;               ///< the successful z, else the best one seen
  double best_reward = -INFINITY;  ///< R_LC of z
  Outcome best_outcome = Outcome::timeout;  ///< outcome of z
};

/// Searches a successful z for the scenario of type Sc with `settings` and `scenario_seed`, with
/// `controller`'s MPC, sampling y ~ N(mean, diag(std^2)) and z = map(y, o) (layout `Layout`,
/// AugmentedLayout or Se3Layout). The first sample is y = 0, the map's own default decision.
/// Stops at the first success or when the budget is spent; `search_seed` names its samples.
template <class Layout, Scenario Sc, Solver S>
DecisionSearchResult search_decision(const typename Sc::Settings& settings,
                                     std::uint64_t scenario_seed, MpcController<S>& controller,
                                     const OutputMap& map, const DecisionSearchOptions& options,
                                     std::uint64_t search_seed,
                                     const EpisodeOptions& episode = {}) {
  using M = typename S::Model;
  options.validate();
  const int n = static_cast<int>(map.offset.size());
  map.validate(n);
  const Observation o = [&] {
    const Sc sc(settings, scenario_seed);
    return observe(sc, sc.ego_start());
  }();
  Random random(search_seed);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd stddev = Eigen::VectorXd::Constant(n, options.initial_std);
  const int elites =
      std::max(1, static_cast<int>(std::ceil(options.elite_fraction * options.population)));
  DecisionSearchResult best;
  std::vector<Eigen::VectorXd> ys(options.population);
  std::vector<double> rewards(options.population);
  while (best.episodes < options.budget) {
    const int count = std::min(options.population, options.budget - best.episodes);
    for (int i = 0; i < count; ++i) {
      ys[i] = mean;
      if (best.episodes + i > 0) {
        for (int j = 0; j < n; ++j) ys[i](j) += stddev(j) * random.normal();
      }
      const Eigen::VectorXd z = map.apply(ys[i], o);
      Sc sc(settings, scenario_seed);
      const auto tracking = Layout::template tracking<M>(z, controller.problem().settings());
      const Episode<M> ep = run_episode(sc, controller, tracking, episode);
      rewards[i] = (ep.merged ? 100.0 : 0.0) - options.collision_weight * ep.collision_speed_sq;
      ++best.episodes;
      if (ep.outcome == Outcome::success || rewards[i] > best.best_reward) {
        best.z = z;
        best.best_reward = rewards[i];
        best.best_outcome = ep.outcome;
      }
      if (ep.outcome == Outcome::success) {
        best.found = true;
        return best;
      }
    }
    if (count < options.population) break;
    std::vector<int> order(count);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return rewards[a] > rewards[b]; });
    Eigen::VectorXd elite_mean = Eigen::VectorXd::Zero(n), elite_sq = Eigen::VectorXd::Zero(n);
    for (int e = 0; e < elites; ++e) {
      elite_mean += ys[order[e]] / elites;
      elite_sq += ys[order[e]].cwiseAbs2() / elites;
    }
    const Eigen::VectorXd elite_std = (elite_sq - elite_mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
    mean = options.smoothing * elite_mean + (1 - options.smoothing) * mean;
    stddev = (options.smoothing * elite_std + (1 - options.smoothing) * stddev)
                 .cwiseMax(options.min_std);
  }
  return best;
}

/// The search for each of `trials` scenarios of an evaluation seeded with `seed` (trial i plays
/// `trial_seed(seed, i)`, the scenarios `evaluate` plays), on `threads` threads with copies of
/// `solver`, each episode run with `episode`. Results are in trial order and independent of the
/// thread count.
template <class Layout, Scenario Sc, Solver S>
std::vector<DecisionSearchResult> search_decisions(
    const typename Sc::Settings& settings, const S& solver, const OutputMap& map,
    const DecisionSearchOptions& options, int trials, std::uint64_t seed, int threads = 0,
    const std::function<void(int, int)>& progress = {}, const EpisodeOptions& episode = {}) {
  detail::require(trials >= 0, "trials", trials, "must be non-negative");
  settings.validate();
  options.validate();
  ControllerPool<S> pool(solver, worker_count(threads, static_cast<std::size_t>(trials)));
  std::vector<DecisionSearchResult> results(trials);
  std::mutex progress_mutex;
  int finished = 0;
  pool.for_each(results.size(), [&](MpcController<S>& controller, std::size_t i) {
    const std::uint64_t scenario = trial_seed(seed, static_cast<int>(i));
    results[i] = search_decision<Layout, Sc>(settings, scenario, controller, map, options,
                                             derive_seed(scenario, 0x736561726368ull), episode);
    if (progress) {
      std::lock_guard lock(progress_mutex);
      progress(++finished, trials);
    }
  });
  return results;
}

}  // namespace hlmpc
