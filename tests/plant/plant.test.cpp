#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "programs/solvers.hpp"
#include "test_messages.hpp"

namespace plant_tests {

using Car = hlmpc::DynamicBicycle;
constexpr double dt = 0.1;
constexpr double inf = std::numeric_limits<double>::infinity();

using hlmpc_tests::message_of;

// The executed values of a channel under `commands`, one per sub-step of h.
std::vector<double> run_channel(const hlmpc::ActuatorChannel& c, double h,
                                const std::vector<double>& commands) {
  hlmpc::ActuatorChannelState s;
  s.reset(c, h, 0.0);
  std::vector<double> out;
  for (double u : commands) out.push_back(s.step(u));
  return out;
}

TEST_CASE(
    "plant: no delay, no lag, infinite limits and linear tyres is the ideal plant, bit for "
    "bit") {
  hlmpc::PlantSettings transparent;
  transparent.acceleration = {0.0, 0.0, inf, -inf, inf};
  transparent.steering = {0.0, 0.0, inf, -inf, inf};
  transparent.friction = inf;
  transparent.substeps = 7;  // irrelevant while nothing acts
  const Car car;
  hlmpc::Plant<Car> plant(car, transparent, dt);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> accel(-6, 3), steer(-0.6, 0.6);
  hlmpc::State<Car> x, y;
  x << 0, -2.5, 0, 5, 0, 0;
  y = x;
  for (int k = 0; k < 300; ++k) {
    const hlmpc::Input<Car> u(accel(rng), steer(rng));
    x = plant.step(x, u);
    y = car.step(y, u, dt);
    REQUIRE((x.array() == y.array()).all());
    CHECK((plant.executed().array() == u.array()).all());
  }
}

TEST_CASE("plant: an episode with an explicitly transparent plant equals the default episode") {
  hlmpc::LaneChangeScenario a(hlmpc::LaneChangeSettings::curriculum(3), 11);
  hlmpc::LaneChangeScenario b(hlmpc::LaneChangeSettings::curriculum(3), 11);
  const hlmpc::MpcProblem<Car> problem(Car{},
                                       hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(
                                           hlmpc::LaneChangeSettings::curriculum(3)));
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> c1(solver), c2(solver);
  hlmpc::HumanExpert expert;
  const auto tracking = hlmpc::AugmentedLayout::tracking<Car>(
      expert.decide(hlmpc::observe(a, a.ego_start())), problem.settings());
  hlmpc::EpisodeOptions explicit_ideal;
  explicit_ideal.plant.substeps = 3;
  const auto e1 = hlmpc::run_episode(a, c1, tracking);
  const auto e2 = hlmpc::run_episode(b, c2, tracking, explicit_ideal);
  CHECK(e1.outcome == e2.outcome);
  CHECK(e1.steps == e2.steps);
  CHECK((e1.final_state.array() == e2.final_state.array()).all());
}

TEST_CASE("plant: the MPC predicts over the dead time from the commands in flight") {
  const auto scenario_settings = hlmpc::LaneChangeSettings::curriculum(3);
  const hlmpc::MpcProblem<Car> problem(
      Car{}, hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(
                 scenario_settings,
                 hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, hlmpc::Actuation::rate_limited)));
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::HumanExpert expert;
  auto run = [&](const hlmpc::EpisodeOptions& options) {
    hlmpc::LaneChangeScenario sc(scenario_settings, 5);
    hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> controller(solver);
    const auto tracking = hlmpc::AugmentedLayout::tracking<Car>(
        expert.decide(hlmpc::observe(sc, sc.ego_start())), problem.settings());
    return hlmpc::run_episode(sc, controller, tracking, options);
  };
  hlmpc::EpisodeOptions options;
  options.record = true;
  SUBCASE("with the ideal plant, which has no dead time, nothing changes") {
    const auto plain = run(options);
    options.predict_dead_time = true;
    const auto predicted = run(options);
    CHECK(plain.steps == predicted.steps);
    CHECK((plain.final_state.array() == predicted.final_state.array()).all());
  }
  SUBCASE("with a dead time of one step, the plan starts where the last command takes the car") {
    options.plant.steering.dead_time = 0.1;
    options.plant.acceleration.dead_time = 0.1;
    options.predict_dead_time = true;
    const auto ep = run(options);
    REQUIRE(ep.log.size() > 10);
    int checked = 0;
    for (std::size_t k = 1; k < ep.log.size(); ++k) {
      if (ep.log[k].plan.cols() == 0) continue;
      const hlmpc::State<Car> expected =
          problem.model().step(ep.log[k].x, ep.log[k - 1].control.u, problem.settings().dt);
      CHECK((ep.log[k].plan.col(0).array() == expected.array()).all());
      ++checked;
    }
    CHECK(checked > 10);
  }
}

TEST_CASE("episode: the ego's motion per step, within the tyres' limit in the passenger car") {
  const auto scenario_settings = hlmpc::LaneChangeSettings::curriculum(3);
  hlmpc::HumanExpert expert;
  // The ideal plant with the paper's MPC (its steering jumps), the passenger car with the
  // programs' MPC for it (rate-limited, predicting over the dead time).
  for (const bool passenger_car : {false, true}) {
    CAPTURE(passenger_car);
    const hlmpc::MpcProblem<Car> problem(
        Car{},
        hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(
            scenario_settings, hlmpc::with_actuation(hlmpc::MpcSettings<Car>{},
                                                     passenger_car ? hlmpc::Actuation::rate_limited
                                                                   : hlmpc::Actuation::paper)));
    hlmpc::ActiveSetSolver<Car> solver(problem);
    hlmpc::EpisodeOptions options;
    options.record = true;
    if (passenger_car) {
      options.plant = hlmpc::PlantSettings::passenger_car();
      options.predict_dead_time = true;
    }
    double peak = 0;
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      hlmpc::LaneChangeScenario sc(scenario_settings, seed);
      hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> controller(solver);
      const auto tracking = hlmpc::AugmentedLayout::tracking<Car>(
          expert.decide(hlmpc::observe(sc, sc.ego_start())), problem.settings());
      const auto ep = hlmpc::run_episode(sc, controller, tracking, options);
      REQUIRE(ep.lateral_accelerations.size() == static_cast<std::size_t>(ep.steps));
      REQUIRE(ep.longitudinal_accelerations.size() == static_cast<std::size_t>(ep.steps));
      for (int k = 0; k + 1 < ep.steps; ++k) {
        const auto& x = ep.log[k].x;
        const auto& next = ep.log[k + 1].x;
        CHECK(ep.lateral_accelerations[k] ==
              doctest::Approx((next(4) - x(4)) / 0.1 + next(3) * next(5)));
        CHECK(ep.longitudinal_accelerations[k] == doctest::Approx((next(3) - x(3)) / 0.1));
        peak = std::max(peak, std::abs(ep.lateral_accelerations[k]));
      }
      hlmpc::TrialRecord rec;
      hlmpc::record_motion(ep, 0.1, rec);
      double hard = 0;
      for (double a : ep.longitudinal_accelerations) hard += -a > hlmpc::hard_braking ? 0.1 : 0.0;
      CHECK(rec.hard_braking_time == doctest::Approx(hard));
    }
    // The ideal plant's linear tyres corner far beyond the road; the passenger car's stay within
    // mu g (a step's average includes the transients, hence the margin).
    if (passenger_car) {
      CHECK(peak <= 1.05 * 0.9 * hlmpc::standard_gravity);
    } else {
      CHECK(peak > 1.05 * 0.9 * hlmpc::standard_gravity);
    }
  }
}

TEST_CASE("actuator channel: dead time, lag, rate and value limits") {
  const double h = 0.01;
  const std::vector<double> step_command(100, 1.0);
  SUBCASE("the dead time holds the command back by whole sub-steps") {
    const auto out = run_channel({0.1, 0.0, inf, -inf, inf}, h, step_command);
    for (int i = 0; i < 10; ++i) CHECK(out[i] == 0.0);
    for (int i = 10; i < 100; ++i) CHECK(out[i] == 1.0);
  }
  SUBCASE("the first-order lag reaches 1 - 1/e after one time constant") {
    const auto out = run_channel({0.0, 0.1, inf, -inf, inf}, h, step_command);
    CHECK(out[9] == doctest::Approx(1.0 - std::exp(-1.0)).epsilon(1e-12));
    CHECK(out[99] == doctest::Approx(1.0 - std::exp(-10.0)).epsilon(1e-12));
  }
  SUBCASE("the rate limit bounds the change per second") {
    const auto out = run_channel({0.0, 0.0, 0.4, -inf, inf}, h, step_command);
    CHECK(out[0] == doctest::Approx(0.004));
    CHECK(out[49] == doctest::Approx(0.2));
    for (std::size_t i = 1; i < out.size(); ++i) CHECK(out[i] - out[i - 1] <= 0.004 + 1e-15);
  }
  SUBCASE("the value limits clip") {
    const auto out = run_channel({0.0, 0.0, inf, -0.6, 0.6}, h, step_command);
    CHECK(out.back() == 0.6);
  }
}

TEST_CASE("plant: on a skid pad the lateral acceleration levels off at about mu g") {
  // A steady circle at rising speed: delta 0.1 rad, v_x from 5 to 30 m/s at 0.5 m/s^2. With
  // linear tyres the car would corner at over 2 g by the end.
  const double mu = 0.9;
  hlmpc::PlantSettings tyres;
  tyres.friction = mu;
  const Car car;
  auto peak_lateral = [&](const hlmpc::PlantSettings& settings, double& late_mean) {
    hlmpc::Plant<Car> plant(car, settings, dt);
    hlmpc::State<Car> x;
    x << 0, 0, 0, 5, 0, 0;
    const hlmpc::Input<Car> u(0.5, 0.1);
    double peak = 0, late_sum = 0;
    int late = 0;
    while (x(3) < 30) {
      const hlmpc::State<Car> next = plant.step(x, u);
      REQUIRE(next.allFinite());
      const double lateral = next(3) * next(5) + (next(4) - x(4)) / dt;
      peak = std::max(peak, lateral);
      if (next(3) > 25) {
        late_sum += lateral;
        ++late;
      }
      x = next;
    }
    late_mean = late_sum / late;
    return peak;
  };
  double late_linear = 0, late_saturating = 0;
  const double linear = peak_lateral(hlmpc::PlantSettings::ideal(), late_linear);
  const double saturating = peak_lateral(tyres, late_saturating);
  const double limit = mu * hlmpc::standard_gravity;
  CHECK(linear > 2 * limit);
  CHECK(saturating <= 1.02 * limit);
  CHECK(late_saturating >= 0.9 * limit);  // levelled off near the limit, not fallen away
}

TEST_CASE("plant: a passenger car's plant keeps its steering within its rate and angle") {
  const Car car;
  hlmpc::Plant<Car> plant(car, hlmpc::PlantSettings::passenger_car(), dt);
  hlmpc::State<Car> x;
  x << 0, -2.5, 0, 6, 0, 0;
  double previous = 0;
  for (int k = 0; k < 60; ++k) {
    const hlmpc::Input<Car> command(k % 20 < 10 ? 3.0 : -6.0, k % 10 < 5 ? 0.6 : -0.6);
    x = plant.step(x, command);
    REQUIRE(x.allFinite());
    const double steer = plant.executed()(1);
    CHECK(std::abs(steer - previous) <= 0.4 * dt + 1e-12);
    CHECK(std::abs(steer) <= 0.6);
    previous = steer;
  }
}

TEST_CASE("plant: a passenger car's lagging brakes stop the car without reversing it") {
  const Car car;
  hlmpc::Plant<Car> plant(car, hlmpc::PlantSettings::passenger_car(), dt);
  hlmpc::State<Car> x;
  x << 0, -2.5, 0.1, 2.0, 0.1, 0.05;
  for (int k = 0; k < 50; ++k) {
    x = plant.step(x, hlmpc::Input<Car>(-6.0, -0.2));
    REQUIRE(x.allFinite());
    CHECK(x(3) >= 0.0);
  }
  CHECK(x(3) == 0.0);
  CHECK(std::abs(x(4)) < 1e-3);
}

TEST_CASE("plant: bad settings are refused with a message that names them") {
  const Car car;
  auto refused = [&](hlmpc::PlantSettings s) {
    return message_of([&] { hlmpc::Plant<Car>(car, s, dt); });
  };
  hlmpc::PlantSettings s = hlmpc::PlantSettings::passenger_car();
  s.steering.dead_time = -0.1;
  CHECK(refused(s).find("plant.steering.dead_time = -0.1") == 0);
  s = hlmpc::PlantSettings::passenger_car();
  s.acceleration.time_constant = NAN;
  CHECK(refused(s).find("plant.acceleration.time_constant") == 0);
  s = hlmpc::PlantSettings::passenger_car();
  s.steering.rate_limit = 0;
  CHECK(refused(s).find("plant.steering.rate_limit") == 0);
  s = hlmpc::PlantSettings::passenger_car();
  s.steering.upper = -1;
  CHECK(refused(s).find("plant.steering.upper") == 0);
  s = hlmpc::PlantSettings::passenger_car();
  s.friction = 0;
  CHECK(refused(s).find("plant.friction = 0") == 0);
  s = hlmpc::PlantSettings::passenger_car();
  s.substeps = 0;
  CHECK(refused(s).find("plant.substeps = 0") == 0);
  CHECK(message_of([&] {
          hlmpc::Plant<Car>(car, hlmpc::PlantSettings::ideal(), 0.0);
        }).find("dt = 0") == 0);
  // The kinematic bicycle has no tyres to saturate.
  CHECK(message_of([] {
          hlmpc::Plant<hlmpc::KinematicBicycle>(hlmpc::KinematicBicycle{},
                                                hlmpc::PlantSettings::passenger_car(), dt);
        }).find("plant.friction") == 0);
  hlmpc::PlantSettings kinematic = hlmpc::PlantSettings::passenger_car();
  kinematic.friction = inf;
  CHECK_NOTHROW(hlmpc::Plant<hlmpc::KinematicBicycle>(hlmpc::KinematicBicycle{}, kinematic, dt));
}

}  // namespace plant_tests
