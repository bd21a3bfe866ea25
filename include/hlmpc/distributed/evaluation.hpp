/// @file
/// An evaluation spread over the ranks: each runs its block of the trials (in its own threads)
/// and rank 0 gathers every trial's record, in trial order. Since a trial's result depends only on
/// its seed, the gathered evaluation equals a single-process one except for the timings.
#pragma once

#include <chrono>

#include "hlmpc/closed_loop/evaluation.hpp"
#include "hlmpc/distributed/byte_buffer.hpp"
#include "hlmpc/distributed/mpi_context.hpp"

namespace hlmpc::distributed {

namespace detail {
inline void put_trial(ByteWriter& w, const TrialRecord& t) {
  w.put(t.trial);
  w.put(t.seed);
  w.put(t.outcome);
  w.put(t.duration);
  w.put(t.steps);
  w.put(t.fallback_steps);
  w.put(t.collision_steps);
  w.put(t.first_contact);
  w.put(t.first_contact_time);
  w.put(t.converged_steps);
  w.put(t.decisions);
  w.put(t.z);
  w.put(t.solve_times);
  w.put(t.steering_rates);
  w.put(t.jerks);
  w.put(t.steering_reversals);
  w.put(t.lateral_accelerations);
  w.put(t.decelerations);
  w.put(t.hard_braking_time);
  w.put(t.new_follower_braking);
}

inline TrialRecord get_trial(ByteReader& r) {
  TrialRecord t;
  t.trial = r.get<int>();
  t.seed = r.get<std::uint64_t>();
  t.outcome = r.get<Outcome>();
  t.duration = r.get<double>();
  t.steps = r.get<int>();
  t.fallback_steps = r.get<int>();
  t.collision_steps = r.get<int>();
  t.first_contact = r.get<Contact>();
  t.first_contact_time = r.get<double>();
  t.converged_steps = r.get<int>();
  t.decisions = r.get<int>();
  t.z = r.vector();
  t.solve_times = r.doubles();
  t.steering_rates = r.doubles();
  t.jerks = r.doubles();
  t.steering_reversals = r.get<int>();
  t.lateral_accelerations = r.doubles();
  t.decelerations = r.doubles();
  t.hard_braking_time = r.get<double>();
  t.new_follower_braking = r.get<double>();
  return t;
}
}  // namespace detail

/// This rank's block of an evaluation of `options.trials` trials: `options` with `first_trial`
/// and `trials` narrowed to it.
inline EvaluationOptions block_of_trials(const MpiContext& mpi, EvaluationOptions options) {
  const auto [begin, end] = mpi.block(static_cast<std::size_t>(std::max(options.trials, 0)));
  options.first_trial += static_cast<int>(begin);
  options.trials = static_cast<int>(end - begin);
  return options;
}

/// Gathers every rank's block of trials, `mine` (from `block_of_trials`), on rank 0, in trial
/// order: the whole evaluation on rank 0 (its wall time from `t0` to the last record received),
/// `mine` elsewhere.
inline Evaluation gather_evaluation(const MpiContext& mpi, Evaluation mine,
                                    std::chrono::steady_clock::time_point t0) {
  ByteWriter w;
  w.put(static_cast<std::uint64_t>(mine.trials.size()));
  for (const auto& t : mine.trials) detail::put_trial(w, t);
  const std::vector<char> all = mpi.gather_to_root(w.bytes());
  if (!mpi.root()) return mine;
  Evaluation ev;
  ev.decision_period = mine.decision_period;
  ByteReader r(all.data(), all.size());
  for (int rank = 0; rank < mpi.size(); ++rank) {
    const auto n = r.get<std::uint64_t>();
    for (std::uint64_t i = 0; i < n; ++i) ev.trials.push_back(detail::get_trial(r));
  }
  ev.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ev;
}

/// `evaluate` over the world: `options.trials` trials in all, this rank running its block.
/// Returns the whole evaluation on rank 0 and this rank's share elsewhere; `progress` reports
/// this rank's trials. The wall time is rank 0's, from start to the last record received.
template <Scenario Sc, Solver S, class D>
Evaluation evaluate(const MpiContext& mpi, const typename Sc::Settings& scenario, const S& solver,
                    const D& decisions, const EvaluationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  Evaluation mine = hlmpc::evaluate<Sc>(scenario, solver, decisions, block_of_trials(mpi, options));
  return gather_evaluation(mpi, std::move(mine), t0);
}

}  // namespace hlmpc::distributed
