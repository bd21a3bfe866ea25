/// @file
/// The evaluation harness: N seeded closed-loop trials of one method, in parallel threads, with
/// success / collision / time-out rates and solve-time statistics.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "hlmpc/closed_loop/controller_pool.hpp"
#include "hlmpc/closed_loop/decision.hpp"
#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/closed_loop/statistics.hpp"
#include "hlmpc/core/parallel.hpp"
#include "hlmpc/core/random.hpp"

namespace hlmpc {

/// Options of an evaluation.
struct EvaluationOptions {
  int trials = 100;        ///< number of episodes
  std::uint64_t seed = 1;  ///< trial i plays the scenario sampled from `trial_seed(seed, i)`
  int threads = 0;         ///< worker threads; 0: one per hardware thread
  /// Index of the first trial: the evaluation runs trials first_trial .. first_trial + trials - 1
  /// (a share of a larger evaluation, as hlmpc/distributed/ hands each process).
  int first_trial = 0;
  EpisodeOptions episode;  ///< per-episode options (decision_period: how often z is re-decided)
  /// Called after each finished trial with (finished, total), from a worker thread, serialised.
  std::function<void(int, int)> progress;
};

/// The scenario seed of trial `trial` of an evaluation seeded with `seed`: every method evaluated
/// with the same seed sees the same scenarios.
constexpr std::uint64_t trial_seed(std::uint64_t seed, int trial) {
  return derive_seed(seed, static_cast<std::uint64_t>(trial));
}

/// One trial of an evaluation.
struct TrialRecord {
  int trial = 0;                          ///< index
  std::uint64_t seed = 0;                 ///< its scenario seed
  Outcome outcome = Outcome::timeout;     ///< how it ended
  double duration = 0.0;                  ///< episode time [s]
  int steps = 0;                          ///< control steps
  int fallback_steps = 0;                 ///< steps not driven by this step's solution
  int collision_steps = 0;                ///< steps ending in contact
  Contact first_contact = Contact::none;  ///< what was touched first
  double first_contact_time = NAN;        ///< [s]
  int converged_steps = 0;                ///< solves that converged
  int decisions = 0;                      ///< decisions taken
  Eigen::VectorXd z;                      ///< the decision vector taken at t = 0
  std::vector<double> solve_times;        ///< per step [s]
  // Comfort (record_comfort), for two-input models whose inputs are (acceleration, steering
  // angle), as the bicycle models'; empty and 0 for other models. The first step is taken against
  // the episode's initial input, zero.
  std::vector<double> steering_rates;  ///< per step, |delta_k - delta_{k-1}| / dt [rad/s]
  std::vector<double> jerks;           ///< per step, |a_k - a_{k-1}| / dt [m/s^3]
  int steering_reversals =
      0;  ///< steps whose steering moved by over half its range (bound to bound)
  // What the lane change cost the ego (the car's motion, from the plant's states).
  std::vector<double> lateral_accelerations;  ///< per step, |lateral acceleration| [m/s^2]
  std::vector<double> decelerations;          ///< per step, max(0, -dv_x/dt) [m/s^2]
  double hard_braking_time = 0.0;             ///< time spent braking harder than hard_braking [s]
  /// What it cost the new follower: its strongest braking [m/s^2] (Episode::new_follower_braking;
  /// NaN where there is none).
  double new_follower_braking = NAN;
};

/// The deceleration above which a step counts as hard braking [m/s^2].
inline constexpr double hard_braking = 4.0;

/// Fills a trial's record of the ego's motion from its episode.
template <VehicleModel M>
void record_motion(const Episode<M>& ep, double dt, TrialRecord& rec) {
  rec.lateral_accelerations.clear();
  rec.decelerations.clear();
  rec.hard_braking_time = 0.0;
  for (double a : ep.lateral_accelerations) rec.lateral_accelerations.push_back(std::abs(a));
  for (double a : ep.longitudinal_accelerations) {
    rec.decelerations.push_back(std::max(0.0, -a));
    if (-a > hard_braking) rec.hard_braking_time += dt;
  }
  rec.new_follower_braking = ep.new_follower_braking;
}

/// Fills a trial's comfort record from the applied inputs of its episode (two-input models).
template <VehicleModel M>
void record_comfort(const std::vector<Input<M>>& inputs, const MpcSettings<M>& settings,
                    TrialRecord& rec) {
  rec.steering_rates.clear();
  rec.jerks.clear();
  rec.steering_reversals = 0;
  if constexpr (M::nu == 2) {
    const double half_range = 0.5 * (settings.input_upper(1) - settings.input_lower(1));
    Input<M> before = Input<M>::Zero();
    for (const Input<M>& u : inputs) {
      const Input<M> change = (u - before).cwiseAbs();
      rec.jerks.push_back(change(0) / settings.dt);
      rec.steering_rates.push_back(change(1) / settings.dt);
      rec.steering_reversals += change(1) > half_range;
      before = u;
    }
  }
}

/// Aggregate of an evaluation. Everything but the timings is independent of the thread count.
struct Evaluation {
  std::vector<TrialRecord> trials;       ///< in trial order
  double wall_time = 0.0;                ///< [s]
  double decision_period = decide_once;  ///< the episodes' decision period [s]

  /// Number of trials with outcome o.
  int count(Outcome o) const {
    return static_cast<int>(std::count_if(trials.begin(), trials.end(),
                                          [o](const TrialRecord& t) { return t.outcome == o; }));
  }
  /// Fraction of trials with outcome o (0 for no trials).
  double rate(Outcome o) const {
    return trials.empty() ? 0.0 : static_cast<double>(count(o)) / trials.size();
  }
  /// Wilson 95 % interval of the rate of outcome o.
  Eigen::Vector2d ci95(Outcome o) const {
    return wilson_interval(count(o), static_cast<int>(trials.size()));
  }
  /// Mean episode time [s].
  double mean_episode_time() const {
    double s = 0.0;
    for (const auto& t : trials) s += t.duration;
    return trials.empty() ? NAN : s / trials.size();
  }
  /// q-quantile of the solve times of all steps of all trials [s].
  double solve_time_quantile(double q) const { return step_quantile(&TrialRecord::solve_times, q); }
  /// q-quantile of the steering rates of all steps of all trials [rad/s] (NaN without any).
  double steering_rate_quantile(double q) const {
    return step_quantile(&TrialRecord::steering_rates, q);
  }
  /// q-quantile of the jerks of all steps of all trials [m/s^3] (NaN without any).
  double jerk_quantile(double q) const { return step_quantile(&TrialRecord::jerks, q); }
  /// q-quantile of the ego's |lateral acceleration| over all steps of all trials [m/s^2].
  double lateral_acceleration_quantile(double q) const {
    return step_quantile(&TrialRecord::lateral_accelerations, q);
  }
  /// q-quantile of the ego's deceleration over all steps of all trials [m/s^2].
  double deceleration_quantile(double q) const {
    return step_quantile(&TrialRecord::decelerations, q);
  }
  /// q-quantile of a per-step record over all steps of all trials (NaN without any).
  double step_quantile(std::vector<double> TrialRecord::*per_step, double q) const {
    std::vector<double> all;
    for (const auto& t : trials) all.insert(all.end(), (t.*per_step).begin(), (t.*per_step).end());
    return quantile(all, q);
  }
  /// Mean time per trial spent braking harder than hard_braking [s].
  double hard_braking_time_per_trial() const {
    double s = 0.0;
    for (const auto& t : trials) s += t.hard_braking_time;
    return trials.empty() ? NAN : s / trials.size();
  }
  /// q-quantile of the time to merge over the successful trials [s] (NaN without any).
  double time_to_merge_quantile(double q) const {
    std::vector<double> all;
    for (const auto& t : trials) {
      if (t.outcome == Outcome::success) all.push_back(t.duration);
    }
    return quantile(all, q);
  }
  /// The new followers' strongest braking over the trials that have one [m/s^2].
  std::vector<double> new_follower_brakings() const {
    std::vector<double> all;
    for (const auto& t : trials) {
      if (std::isfinite(t.new_follower_braking)) all.push_back(t.new_follower_braking);
    }
    return all;
  }
  /// The share of the trials with a new follower whose follower braked harder than `limit`
  /// [m/s^2] (NaN without any).
  double new_follower_share_above(double limit) const {
    const auto all = new_follower_brakings();
    if (all.empty()) return NAN;
    return static_cast<double>(
               std::count_if(all.begin(), all.end(), [limit](double b) { return b > limit; })) /
           all.size();
  }
  /// Bound-to-bound steering reversals over all trials.
  long steering_reversals() const {
    long s = 0;
    for (const auto& t : trials) s += t.steering_reversals;
    return s;
  }
  /// Total number of control steps.
  long steps() const {
    long s = 0;
    for (const auto& t : trials) s += t.steps;
    return s;
  }
  /// Total number of fallback steps.
  long fallback_steps() const {
    long s = 0;
    for (const auto& t : trials) s += t.fallback_steps;
    return s;
  }
};

/// Runs `options.trials` episodes of scenario type Sc (settings `scenario`) with decisions from
/// `decisions` and copies of `solver`, in parallel. Exceptions from a trial are rethrown.
template <Scenario Sc, Solver S, DecisionSource D>
Evaluation evaluate(const typename Sc::Settings& scenario, const S& solver, const D& decisions,
                    const EvaluationOptions& options) {
  using M = typename S::Model;
  detail::require(options.trials >= 0, "trials", options.trials, "must be non-negative");
  detail::require(options.threads >= 0, "threads", options.threads, "must be non-negative");
  detail::require(options.first_trial >= 0, "first_trial", options.first_trial,
                  "must be non-negative");
  scenario.validate();
  validate_decision_period(options.episode.decision_period);
  const auto t0 = std::chrono::steady_clock::now();
  Evaluation ev;
  ev.trials.resize(options.trials);
  const int threads = worker_count(options.threads, static_cast<std::size_t>(options.trials));
  ControllerPool<S> pool(solver, threads);
  std::mutex progress_mutex;
  int finished = 0;
  pool.for_each(ev.trials.size(), [&](MpcController<S>& controller, std::size_t i) {
    TrialRecord& rec = ev.trials[i];
    rec.trial = options.first_trial + static_cast<int>(i);
    rec.seed = trial_seed(options.seed, rec.trial);
    Sc sc(scenario, rec.seed);
    const MpcSettings<M>& settings = controller.solver().problem().settings();
    auto decide = [&](const Observation& o, double t) {
      const Eigen::VectorXd z = decide_at(decisions, o, t);
      if (t == 0.0) rec.z = z;
      return decision_tracking<typename D::Layout, M>(z, settings, t);
    };
    Episode<M> ep = run_episode(sc, controller, decide, options.episode);
    rec.outcome = ep.outcome;
    rec.decisions = ep.decisions;
    rec.duration = ep.duration;
    rec.steps = ep.steps;
    rec.fallback_steps = ep.fallback_steps;
    rec.collision_steps = ep.collision_steps;
    rec.first_contact = ep.first_contact;
    rec.first_contact_time = ep.first_contact_time;
    rec.converged_steps =
        static_cast<int>(std::count(ep.statuses.begin(), ep.statuses.end(), Status::converged));
    rec.solve_times = std::move(ep.solve_times);
    record_comfort(ep.inputs, settings, rec);
    record_motion(ep, settings.dt, rec);
    if (options.progress) {
      std::lock_guard lock(progress_mutex);
      options.progress(++finished, options.trials);
    }
  });
  ev.decision_period = options.episode.decision_period;
  ev.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ev;
}

}  // namespace hlmpc
