// The SUMO co-simulation (built and run where SUMO is installed): the generated road, the
// time-0 placement, an episode end to end on the straight and the ring road, a deliberate
// collision seen by both checks, and the one-simulation-per-process rule.
#include "hlmpc/sumo/sumo_scenario.hpp"

#include <doctest/doctest.h>

#include <stdexcept>

#include "hlmpc/hlmpc.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;
using hlmpc::SumoLaneChangeScenario;
using hlmpc::SumoLaneChangeSettings;

static_assert(hlmpc::Scenario<SumoLaneChangeScenario>);
static_assert(hlmpc::StepsEgo<SumoLaneChangeScenario, Car>);

SumoLaneChangeSettings ring(int curriculum) {
  auto s = SumoLaneChangeSettings::curriculum(curriculum);
  s.network.road = hlmpc::SumoRoad::ring;
  return s;
}

// SUMO's own report of a vehicle's centre, in the scenario frame.
hlmpc::FramePose sumo_centre(const SumoLaneChangeScenario& sc, const std::string& id) {
  const auto p = libsumo::Vehicle::getPosition(id);
  const double heading = (90.0 - libsumo::Vehicle::getAngle(id)) * std::numbers::pi / 180;
  auto f = sc.centreline().to_frame(
      {p.x - 2.0 * std::cos(heading), p.y - 2.0 * std::sin(heading), heading});
  f.s -= sc.shift();
  return f;
}

}  // namespace

TEST_CASE("sumo: the generated road has the numerical scenario's lanes") {
  for (const auto& settings : {SumoLaneChangeSettings::curriculum(3), ring(3)}) {
    const SumoLaneChangeScenario sc(settings, 1);
    const auto& net = hlmpc::detail::SumoSession::instance().network(settings.network);
    CAPTURE(hlmpc::to_string(settings.network.road));
    for (int lane = 0; lane < 3; ++lane) {
      const auto& shape = net.lane(false, lane).shape;
      for (const auto& p : {shape.front(), shape[shape.size() / 2], shape.back()}) {
        const auto f = net.centreline().to_frame({p.x(), p.y(), 0.0});
        CHECK(std::abs(f.d - (-2.5 + 5.0 * lane)) < 0.01);  // SUMO offsets the sampled shape
      }
    }
    // The ego lane ends at closure_s (a junction of radius 0), the dead end is there, and the
    // other lanes go on without a gap.
    CHECK(std::abs(net.ego_lane_end_s() - settings.network.closure_s) < 0.1);
    for (int lane = 1; lane < 3; ++lane) {
      const auto end = net.lane(false, lane).shape.back();
      const auto start = net.lane(true, lane - 1).shape.front();
      CHECK((end - start).norm() < 0.1);
    }
    CHECK(sc.dead_end_x() + sc.shift() == doctest::Approx(net.ego_lane_end_s()));
  }
}

TEST_CASE("sumo: at time 0 every car stands where the numerical scenario puts it") {
  const auto settings = SumoLaneChangeSettings::curriculum(2);
  const hlmpc::LaneChangeScenario numeric(settings.traffic, 7);
  SumoLaneChangeScenario sc(settings, 7);
  CHECK(sc.chance().x == doctest::Approx(numeric.chance().x).epsilon(0.02));
  CHECK(sc.ego_start().x == numeric.ego_start().x);
  sc.advance(0.1);  // starts SUMO; one step of traffic
  CHECK(sc.vehicle_count() == static_cast<int>(numeric.obstacles().size()));  // cars + ego
  CHECK(sc.chance().x == doctest::Approx(numeric.chance().x).epsilon(0.03));
  CHECK(sc.nearest_front_vehicle().x ==
        doctest::Approx(numeric.nearest_front_vehicle().x).epsilon(0.02));
  const auto ego = sumo_centre(sc, SumoLaneChangeScenario::ego_id);
  CHECK(ego.s == doctest::Approx(numeric.ego_start().x).epsilon(0.05));
  CHECK(ego.d == doctest::Approx(-2.5).epsilon(1e-3));
  CHECK_THROWS_AS(sc.advance(0.05), hlmpc::invalid_argument);  // not SUMO's step length
  // The start is collision-free: no two cars of the traffic overlap.
  for (int k = 0; k < 20; ++k) {
    for (const auto& c : libsumo::Simulation::getCollisions()) {
      const bool ego = c.collider == SumoLaneChangeScenario::ego_id ||
                       c.victim == SumoLaneChangeScenario::ego_id;
      CHECK_MESSAGE(ego, (c.collider + " hit " + c.victim));
    }
    sc.advance(0.1);
  }
}

TEST_CASE("sumo: an MPC-HE episode runs end to end, the ego placed in SUMO every step") {
  for (const auto& settings : {SumoLaneChangeSettings::curriculum(3), ring(3)}) {
    CAPTURE(hlmpc::to_string(settings.network.road));
    const hlmpc::MpcProblem<Car> problem(
        Car{}, hlmpc::mpc_settings_for<SumoLaneChangeScenario, Car>(settings));
    hlmpc::StructuredSolver<Car> solver(problem);
    hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
    SumoLaneChangeScenario sc(settings, 3);
    const auto z = hlmpc::HumanExpert{}.decide(hlmpc::observe(sc, sc.ego_start()));
    const auto tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
    hlmpc::EpisodeOptions options;
    options.record = true;
    const auto ep = hlmpc::run_episode(sc, controller, tracking, options);
    CHECK(ep.steps > 10);
    CHECK(ep.fallback_steps < ep.steps);
    // SUMO's ego is where hlmpc's model put it.
    const auto ego = sumo_centre(sc, SumoLaneChangeScenario::ego_id);
    CHECK(ego.s == doctest::Approx(ep.final_state(0)).epsilon(1e-6).scale(100));
    CHECK(ego.d == doctest::Approx(ep.final_state(1)).epsilon(1e-6).scale(10));
    // The traffic moved under SUMO: the gap travels with the flow.
    CHECK(sc.chance().x > ep.log.front().chance.x);
  }
}

TEST_CASE("sumo: a deliberate rear-end collision is seen by SUMO and by hlmpc's own check") {
  auto settings = SumoLaneChangeSettings::curriculum(1);
  SumoLaneChangeScenario sc(settings, 5);
  const Car car;
  hlmpc::State<Car> x = hlmpc::state_at<Car>(sc.ego_start());
  hlmpc::Input<Car> u;
  u << 1.0, 0.0;  // full throttle, straight on, into the front platoon
  bool sumo_saw = false, geometric_saw = false;
  for (int k = 0; k < 300 && !(sumo_saw && geometric_saw); ++k) {
    x = sc.step_ego(car, x, u, 0.1);
    sc.advance(0.1);
    const hlmpc::OrientedBox body{x(0), x(1), x(2), 4.0, 2.0};
    sumo_saw = sumo_saw || sc.sumo_collision();
    geometric_saw = geometric_saw || sc.geometric_contact(body) == hlmpc::Contact::vehicle;
    if (sc.sumo_collision() || sc.geometric_contact(body) != hlmpc::Contact::none) {
      CHECK(sc.contact(body) != hlmpc::Contact::none);
    }
  }
  CHECK(sumo_saw);
  CHECK(geometric_saw);
}

TEST_CASE("sumo: one simulation per process") {
  const auto settings = SumoLaneChangeSettings::curriculum(3);
  SumoLaneChangeScenario first(settings, 1);
  SumoLaneChangeScenario second(settings, 2);  // constructing is free: SUMO starts lazily
  first.advance(0.1);
  CHECK_THROWS_WITH_AS(second.advance(0.1), doctest::Contains("one simulation per process"),
                       std::logic_error);
}
