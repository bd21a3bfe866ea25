// Cost of one model step and of its Jacobians.
#include <benchmark/benchmark.h>

#include "hlmpc/hlmpc.hpp"

template <class M>
static void step(benchmark::State& state) {
  const M model;
  hlmpc::State<M> x = hlmpc::State<M>::Zero();
  x(3) = 5.0;
  const hlmpc::Input<M> u(0.5, 0.05);
  for (auto _ : state) {
    x = model.step(x, u, 0.1);
    x(0) = 0.0;
    benchmark::DoNotOptimize(x);
  }
}

template <class M>
static void jacobians(benchmark::State& state) {
  const M model;
  hlmpc::State<M> x = hlmpc::State<M>::Zero();
  x(3) = 5.0;
  const hlmpc::Input<M> u(0.5, 0.05);
  hlmpc::StateJacobian<M> a;
  hlmpc::InputJacobian<M> b;
  for (auto _ : state) {
    model.jacobians(x, u, 0.1, a, b);
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
  }
}

BENCHMARK_TEMPLATE(step, hlmpc::DynamicBicycle);
BENCHMARK_TEMPLATE(step, hlmpc::KinematicBicycle);
BENCHMARK_TEMPLATE(jacobians, hlmpc::DynamicBicycle);
BENCHMARK_TEMPLATE(jacobians, hlmpc::KinematicBicycle);
BENCHMARK_MAIN();
