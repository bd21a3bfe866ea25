// MPC solve time per solver: cold solves of seeded lane-change instances, and warm solves along a
// closed-loop receding-horizon lane change (100 steps of 0.1 s), with iterations and per-solve
// median / p99 as counters. Solvers are compared in the same run (docs/benchmarks.md).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/testing/lane_change_instances.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once
#ifdef HLMPC_HAVE_IPOPT
#include "hlmpc/solvers/ipopt_solver.hpp"
#endif

namespace {

using Car = hlmpc::DynamicBicycle;

hlmpc::MpcInstance<Car> lane_change_instance(int seed) {
  return hlmpc::testing::lane_change_instance(static_cast<unsigned>(seed));
}

void percentiles(benchmark::State& state, std::vector<double>& ms, std::vector<double>& its) {
  std::sort(ms.begin(), ms.end());
  state.counters["p50_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  double sum = 0;
  for (double i : its) sum += i;
  state.counters["iterations"] = sum / static_cast<double>(its.size());
}

// The benchmark's MPC: the paper's, or with a passenger car's input-rate bounds.
template <hlmpc::Actuation A>
hlmpc::MpcProblem<Car> problem_for() {
  return hlmpc::MpcProblem<Car>(Car{}, hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, A));
}

template <class S>
S make_solver(const hlmpc::MpcProblem<Car>& problem, bool rti = false) {
  if constexpr (std::is_same_v<S, hlmpc::StructuredSolver<Car>>) {
    hlmpc::StructuredSolverSettings s;
    s.real_time_iteration = rti;
    return S(problem, s);
  } else if constexpr (std::is_same_v<S, hlmpc::ActiveSetSolver<Car>>) {
    hlmpc::ActiveSetSolverSettings s;
    s.real_time_iteration = rti;
    return S(problem, s);
  } else {
    return S(problem);
  }
}

template <class S, hlmpc::Actuation A = hlmpc::Actuation::paper>
void cold(benchmark::State& state) {
  const hlmpc::MpcProblem<Car> problem = problem_for<A>();
  auto solver = make_solver<S>(problem);
  std::vector<double> ms, its;
  int seed = 0;
  for (auto _ : state) {
    const auto in = lane_change_instance(seed++ % 16);
    const auto& r = solver.solve(in);
    ms.push_back(r.solve_time * 1e3);
    its.push_back(r.iterations);
    benchmark::DoNotOptimize(r.cost);
  }
  percentiles(state, ms, its);
}

// One closed-loop run per benchmark iteration; each of its 100 warm solves is timed. The executed
// closed-loop cost (the stage cost of every applied state and input) compares controllers, for
// example the real-time iteration against the converged one.
template <class S, bool rti = false, hlmpc::Actuation A = hlmpc::Actuation::paper>
void warm_closed_loop(benchmark::State& state) {
  const hlmpc::MpcProblem<Car> problem = problem_for<A>();
  auto solver = make_solver<S>(problem, rti);
  std::vector<double> ms, its;
  double executed_cost = 0;
  int seed = 0;
  for (auto _ : state) {
    auto in = lane_change_instance(seed++ % 16);
    if constexpr (rti) {
      // Like acados' SQP-RTI, the loop starts from a converged solution, then iterates once per
      // step.
      auto settings = solver.settings();
      settings.real_time_iteration = false;
      solver.set_settings(settings);
    }
    const auto* r = &solver.solve(in);
    if constexpr (rti) {
      auto settings = solver.settings();
      settings.real_time_iteration = true;
      solver.set_settings(settings);
    }
    for (int step = 0; step < 100; ++step) {
      executed_cost += problem.state_cost(in, 0, in.x0) +
                       problem.input_cost(hlmpc::Input<Car>(r->u.col(0)), in.u_prev);
      in.u_prev = r->u.col(0);
      in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), hlmpc::Input<Car>(r->u.col(0)), 0.1);
      in.t += 0.1;
      in.x_goal(0) += 0.1 * in.x_goal(3);
      r = &solver.solve(in, hlmpc::WarmStart::shifted);
      ms.push_back(r->solve_time * 1e3);
      its.push_back(r->iterations);
    }
  }
  percentiles(state, ms, its);
  state.counters["closed_loop_cost"] = executed_cost / static_cast<double>(state.iterations());
}

#ifdef HLMPC_HAVE_IPOPT
// Cold-start optimality: on 60 instances not in the timed cold set (seeds 1000-1059), the
// fraction whose converged cost is at most IPOPT's (cold, its default tolerance) x (1 + 1e-4),
// and the median and largest relative excess (issue 14's target: 95 %).
template <class S, hlmpc::Actuation A = hlmpc::Actuation::paper>
void cold_optimality(benchmark::State& state) {
  const hlmpc::MpcProblem<Car> problem = problem_for<A>();
  auto solver = make_solver<S>(problem);
  hlmpc::IpoptSolver<Car> ipopt(problem);
  constexpr int count = 60;
  std::vector<double> excess;
  for (auto _ : state) {
    excess.clear();
    for (int i = 0; i < count; ++i) {
      const auto in = lane_change_instance(1000 + i);
      const double reference = ipopt.solve(in).cost;
      const double cost = solver.solve(in).cost;
      excess.push_back((cost - reference) / std::abs(reference));
    }
  }
  std::sort(excess.begin(), excess.end());
  const auto within =
      std::count_if(excess.begin(), excess.end(), [](double e) { return e <= 1e-4; });
  state.counters["within_1e-4"] = static_cast<double>(within) / count;
  state.counters["median_excess"] = excess[count / 2];
  state.counters["worst_excess"] = excess.back();
}
#endif

}  // namespace

BENCHMARK_TEMPLATE(cold, hlmpc::StructuredSolver<Car>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::StructuredSolver<Car>)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::StructuredSolver<Car>, true)
    ->Name("warm_closed_loop_rti<StructuredSolver>")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
BENCHMARK_TEMPLATE(cold, hlmpc::ActiveSetSolver<Car>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::ActiveSetSolver<Car>)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::ActiveSetSolver<Car>, true)
    ->Name("warm_closed_loop_rti<ActiveSetSolver>")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
BENCHMARK_TEMPLATE(cold, hlmpc::NloptSolver<Car>)->Unit(benchmark::kMillisecond)->Iterations(8);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::NloptSolver<Car>)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
#ifdef HLMPC_HAVE_IPOPT
BENCHMARK_TEMPLATE(cold_optimality, hlmpc::StructuredSolver<Car>)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_TEMPLATE(cold_optimality, hlmpc::ActiveSetSolver<Car>)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_TEMPLATE(cold, hlmpc::IpoptSolver<Car>)->Unit(benchmark::kMillisecond)->Iterations(16);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::IpoptSolver<Car>)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
#endif
// The same, with the rate-limited MPC (docs/benchmarks.md: side by side with the paper's).
constexpr auto limited = hlmpc::Actuation::rate_limited;
BENCHMARK_TEMPLATE(cold, hlmpc::ActiveSetSolver<Car>, limited)
    ->Name("cold<ActiveSetSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(cold, hlmpc::StructuredSolver<Car>, limited)
    ->Name("cold<StructuredSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::ActiveSetSolver<Car>, false, limited)
    ->Name("warm_closed_loop<ActiveSetSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::ActiveSetSolver<Car>, true, limited)
    ->Name("warm_closed_loop_rti<ActiveSetSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
BENCHMARK_TEMPLATE(warm_closed_loop, hlmpc::StructuredSolver<Car>, false, limited)
    ->Name("warm_closed_loop<StructuredSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
#ifdef HLMPC_HAVE_IPOPT
BENCHMARK_TEMPLATE(cold_optimality, hlmpc::ActiveSetSolver<Car>, limited)
    ->Name("cold_optimality<ActiveSetSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_TEMPLATE(cold_optimality, hlmpc::StructuredSolver<Car>, limited)
    ->Name("cold_optimality<StructuredSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_TEMPLATE(cold, hlmpc::IpoptSolver<Car>, limited)
    ->Name("cold<IpoptSolver>/rate_limited")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(16);
#endif
BENCHMARK_MAIN();
