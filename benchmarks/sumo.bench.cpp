// The SUMO co-simulation: one traffic step (SUMO's step, the speed commands, the readback of
// every car into the centreline frame, the ego placed by moveToXY) with the scenario's 62
// vehicles and with about 100, on the straight and the ring road; and one SUMO start (the
// traffic written, loaded and inserted). Counter: vehicles in the simulation.
#include <benchmark/benchmark.h>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/sumo/sumo_scenario.hpp"

namespace {

using Car = hlmpc::DynamicBicycle;

hlmpc::SumoLaneChangeSettings settings_for(const benchmark::State& state) {
  auto s = hlmpc::SumoLaneChangeSettings::curriculum(3);
  if (state.range(0) == 1) s.network.road = hlmpc::SumoRoad::ring;
  if (state.range(1) == 1) {  // about 100 vehicles
    s.traffic.cars_ahead = 30;
    s.traffic.upper_lane_cars = 54;
  }
  return s;
}

void sumo_step(benchmark::State& state) {
  const auto settings = settings_for(state);
  const Car car;
  std::uint64_t seed = 0;
  int vehicles = 0;
  while (state.KeepRunningBatch(100)) {
    state.PauseTiming();
    hlmpc::SumoLaneChangeScenario sc(settings, seed++);
    hlmpc::State<Car> x = hlmpc::state_at<Car>(sc.ego_start());
    hlmpc::Input<Car> u = hlmpc::Input<Car>::Zero();
    sc.advance(0.1);  // starts SUMO, outside the timing
    vehicles = sc.vehicle_count();
    state.ResumeTiming();
    for (int k = 0; k < 100; ++k) {
      x = sc.step_ego(car, x, u, 0.1);
      sc.advance(0.1);
    }
  }
  state.counters["vehicles"] = vehicles;
}

void sumo_start(benchmark::State& state) {
  const auto settings = settings_for(state);
  std::uint64_t seed = 0;
  for (auto _ : state) {
    hlmpc::SumoLaneChangeScenario sc(settings, seed++);
    sc.advance(0.1);
    benchmark::DoNotOptimize(sc.chance());
  }
}

}  // namespace

// Arguments: road (0 straight, 1 ring), traffic (0: the scenario's 62 vehicles, 1: about 100).
BENCHMARK(sumo_step)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMicrosecond);
BENCHMARK(sumo_start)->Args({0, 0})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
