// Closed-loop throughput: one episode, and the 100-trial MPC-HE evaluation of the scenario issue
// (curriculum 3) on 1 and 2 threads, with the structured (interior-point) and the active-set
// solver. Counters: success rate, steps per second.
#include <benchmark/benchmark.h>

#include "hlmpc/hlmpc.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;

template <class Sc, class S>
S solver_for(const typename Sc::Settings& s) {
  return S(hlmpc::MpcProblem<Car>(Car{}, hlmpc::mpc_settings_for<Sc, Car>(s)));
}

template <class S>
void episode(benchmark::State& state) {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  auto solver = solver_for<hlmpc::LaneChangeScenario, S>(settings);
  hlmpc::MpcController<S> controller(solver);
  long steps = 0;
  std::uint64_t trial = 0;
  for (auto _ : state) {
    hlmpc::LaneChangeScenario sc(settings, hlmpc::trial_seed(1, trial++ % 100));
    const auto z = hlmpc::HumanExpert{}.decide(hlmpc::observe(sc, sc.ego_start()));
    const auto ep = hlmpc::run_episode(
        sc, controller, hlmpc::AugmentedLayout::tracking<Car>(z, solver.problem().settings()));
    steps += ep.steps;
  }
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
}

template <class Sc, class S>
void evaluation(benchmark::State& state) {
  const auto settings = Sc::Settings::curriculum(3);
  const auto solver = solver_for<Sc, S>(settings);
  hlmpc::EvaluationOptions o;
  o.trials = 100;
  o.seed = 1;
  o.threads = static_cast<int>(state.range(0));
  double success = 0;
  long steps = 0;
  for (auto _ : state) {
    const auto ev = hlmpc::evaluate<Sc>(settings, solver, hlmpc::HumanExpert{}, o);
    success = ev.rate(hlmpc::Outcome::success);
    steps += ev.steps();
  }
  state.counters["success"] = success;
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
}

}  // namespace

using Structured = hlmpc::StructuredSolver<Car>;
using ActiveSet = hlmpc::ActiveSetSolver<Car>;

BENCHMARK_TEMPLATE(episode, Structured)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(episode, ActiveSet)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(evaluation, hlmpc::LaneChangeScenario, Structured)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();
BENCHMARK_TEMPLATE(evaluation, hlmpc::LaneChangeScenario, ActiveSet)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();
BENCHMARK_TEMPLATE(evaluation, hlmpc::ReferenceScenario, Structured)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

BENCHMARK_MAIN();
