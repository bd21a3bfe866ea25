// The definition of evaluate_pair (evaluation_pair.hpp), for the translation units that
// instantiate it.
#pragma once

#include <stdexcept>

#include "hlmpc/closed_loop/episode.hpp"
#include "hlmpc/distributed/launch.hpp"
#include "programs/evaluation_pair.hpp"

namespace programs {

template <class Sc, class S>
hlmpc::Evaluation evaluate_pair(const EvaluationRequest& r,
                                const typename Sc::Settings& curriculum_settings) {
  auto settings = curriculum_settings;
  if (r.flow_speed_std) {
    if constexpr (requires { settings.flow_speed_std; }) {
      settings.flow_speed_std = *r.flow_speed_std;
    } else {
      throw std::invalid_argument("--flow-speed-std applies to the paper scenario only");
    }
  }
  const hlmpc::MpcProblem<Car> problem(Car{}, mpc_settings_for<Sc>(r.common, settings));
  const S solver = make_solver<S>(r.common, problem);
  const auto [begin, end] =
      hlmpc::distributed::block_of(r.rank, r.ranks, static_cast<std::size_t>(r.trials));
  hlmpc::EvaluationOptions eo;
  eo.first_trial = static_cast<int>(begin);
  eo.trials = static_cast<int>(end - begin);
  eo.seed = r.seed;
  eo.threads = threads_for(r.common.sim, r.threads);
  if (r.progress) eo.progress = r.progress;
  set_world(r.common, eo.episode);
  return with_decision_source(r.common, problem.settings(), [&](const auto& decisions) {
    eo.episode.decision_period = decision_period_for(r.common, decisions);
    return hlmpc::evaluate<Sc>(settings, solver, decisions, eo);
  });
}

}  // namespace programs
