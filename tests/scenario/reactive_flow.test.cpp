#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "test_messages.hpp"

namespace reactive_flow_tests {

using hlmpc::DriverType;
using hlmpc::ReactiveLane;

using hlmpc_tests::message_of;

// A follower at 0 behind a leader whose rear is `leader_gap` ahead of the follower's front, both
// at `speed`.
ReactiveLane two_cars(DriverType follower, double leader_gap, double speed) {
  const double length = 4.0;
  return ReactiveLane(hlmpc::ReactiveFlowSettings{}, length, {0.0, leader_gap + length},
                      {speed, speed}, {follower, DriverType::ignoring});
}

// The gap from car 0's front to a point moving at `speed` from `start`, after `seconds`, with
// the ego there showing its intention (not yet in the lane).
double gap_to_ego_after(DriverType follower, double seconds) {
  const double v = 4.0;
  ReactiveLane lane = two_cars(follower, 12.0, v);
  ReactiveLane::Ego ego;
  ego.intends = true;
  double ego_rear = 2.0 + 3.0;  // 3 m ahead of the follower's front
  for (int k = 0; k < static_cast<int>(seconds / 0.1); ++k) {
    ego.rear = ego_rear;
    ego.front = ego_rear + 4.0;
    ego.speed = v;
    lane.advance(0.1, v, &ego);
    ego_rear += v * 0.1;
  }
  return ego_rear - (lane.position(0) + 2.0);
}

TEST_CASE("reacting flow: a yielding driver opens a gap for the ego, an ignoring one does not") {
  const double yielding = gap_to_ego_after(DriverType::yielding, 5.0);
  const double ignoring = gap_to_ego_after(DriverType::ignoring, 5.0);
  // The yielding driver falls back to its desired gap behind the ego (2.5 m + 1 s x 4 m/s).
  CHECK(yielding >= 6.0);
  CHECK(ignoring == doctest::Approx(3.0).epsilon(0.02));
}

TEST_CASE("reacting flow: a closing driver closes the gap in front of it when the ego approaches") {
  const double v = 4.0;
  for (const DriverType t : {DriverType::closing, DriverType::ignoring}) {
    CAPTURE(hlmpc::name_of(t));
    ReactiveLane lane = two_cars(t, 12.0, v);
    ReactiveLane::Ego ego;
    ego.intends = true;
    for (int k = 0; k < 50; ++k) {
      // The ego alongside the gap, just ahead of the follower, in its own lane.
      ego.rear = lane.position(0) + 2.0 + 1.0;
      ego.front = ego.rear + 4.0;
      ego.speed = v;
      lane.advance(0.1, v, &ego);
    }
    const double gap = lane.position(1) - lane.position(0) - 4.0;
    if (t == DriverType::closing) {
      CHECK(gap < 8.0);
      CHECK(gap > 0.0);
    } else {
      CHECK(gap == doctest::Approx(12.0).epsilon(0.01));
    }
  }
}

TEST_CASE("reacting flow: the ego in the lane is the leader of the car behind it") {
  for (const DriverType t : {DriverType::yielding, DriverType::ignoring, DriverType::closing}) {
    CAPTURE(hlmpc::name_of(t));
    ReactiveLane lane = two_cars(t, 30.0, 6.0);
    ReactiveLane::Ego ego;  // stopped 8 m ahead of the follower, in its lane
    ego.in_lane = true;
    ego.rear = 2.0 + 8.0;
    ego.front = ego.rear + 4.0;
    ego.speed = 0.0;
    for (int k = 0; k < 100; ++k) {
      lane.advance(0.1, 6.0, &ego);
      REQUIRE(lane.position(0) + 2.0 <= ego.rear);
    }
    CHECK(lane.speed(0) == doctest::Approx(0.0).epsilon(1e-6));
  }
}

TEST_CASE("reacting flow: the flow alone never collides (200 seeded trials per curriculum)") {
  for (int curriculum = 1; curriculum <= 3; ++curriculum) {
    auto settings = hlmpc::LaneChangeSettings::curriculum(curriculum);
    settings.traffic = hlmpc::TrafficModel::reactive;
    settings.flow_speed_std *= 2.0;  // harsher speed changes than any curriculum's
    for (std::uint64_t seed = 1; seed <= 200; ++seed) {
      hlmpc::LaneChangeScenario sc(settings, seed);
      for (int k = 0; k < 150; ++k) {
        // The lane's cars from the rearmost to the frontmost: each must end before the next
        // begins (so the order holds too, and no two cars overlap).
        const auto obstacles = sc.obstacles();
        std::vector<int> lane;
        for (int i = settings.cars_behind - 1; i >= 0; --i) lane.push_back(i);
        for (int i = 0; i < settings.cars_ahead; ++i) lane.push_back(settings.cars_behind + i);
        for (std::size_t j = 1; j < lane.size(); ++j) {
          const auto rear = obstacles[lane[j - 1]].body.longitudinal_extent();
          const auto front = obstacles[lane[j]].body.longitudinal_extent();
          if (rear(1) > front(0)) {
            FAIL_CHECK("cars " << lane[j - 1] << " and " << lane[j] << " overlap, seed " << seed
                               << ", curriculum " << curriculum << ", step " << k);
          }
        }
        sc.advance(0.1);
      }
    }
  }
}

TEST_CASE("reacting flow: the paper's traffic is unchanged by observing the ego") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  hlmpc::LaneChangeScenario observed(settings, 9), plain(settings, 9);
  for (int k = 0; k < 100; ++k) {
    observed.observe_ego({observed.chance().x, 2.5, 0.0, 4.0, 2.0}, 4.0);
    observed.advance(0.1);
    plain.advance(0.1);
  }
  const auto a = observed.obstacles(), b = plain.obstacles();
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].body.x == b[i].body.x);
    CHECK(a[i].speed == b[i].speed);
  }
}

TEST_CASE("reacting flow: the gap starts as spec §4's, the same for the same seed") {
  auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  settings.traffic = hlmpc::TrafficModel::reactive;
  hlmpc::LaneChangeScenario a(settings, 21), b(settings, 21);
  hlmpc::LaneChangeScenario paper(hlmpc::LaneChangeSettings::curriculum(3), 21);
  CHECK(a.chance().x == doctest::Approx(paper.chance().x));
  CHECK(a.chance().speed == doctest::Approx(paper.chance().speed));
  CHECK((a.ego_start().x == paper.ego_start().x && a.dead_end_x() == paper.dead_end_x()));
  const auto rear = a.obstacles()[0].body.longitudinal_extent();
  const auto front = a.obstacles()[settings.cars_behind].body.longitudinal_extent();
  CHECK(front(0) - rear(1) == doctest::Approx(settings.gap_length));
  for (int k = 0; k < 50; ++k) {
    a.advance(0.1);
    b.advance(0.1);
  }
  for (std::size_t i = 0; i < a.obstacles().size(); ++i) {
    CHECK(a.obstacles()[i].body.x == b.obstacles()[i].body.x);
  }
}

TEST_CASE("reacting flow: the follow-up after a merge reports the new follower's braking only") {
  using Car = hlmpc::DynamicBicycle;
  auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  settings.traffic = hlmpc::TrafficModel::reactive;
  const hlmpc::MpcProblem<Car> problem(
      Car{}, hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(settings));
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::HumanExpert expert;
  auto run = [&](std::uint64_t seed, double follow_up) {
    hlmpc::LaneChangeScenario sc(settings, seed);
    hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> controller(solver);
    const auto tracking = hlmpc::AugmentedLayout::tracking<Car>(
        expert.decide(hlmpc::observe(sc, sc.ego_start())), problem.settings());
    hlmpc::EpisodeOptions options;
    options.moving_goal = true;
    options.follow_up = follow_up;
    return hlmpc::run_episode(sc, controller, tracking, options);
  };
  int merges = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const auto ends = run(seed, 0.0);
    const auto goes_on = run(seed, 5.0);
    CHECK(ends.outcome == goes_on.outcome);
    CHECK(ends.steps == goes_on.steps);
    CHECK(ends.duration == goes_on.duration);
    CHECK(ends.solve_times.size() == goes_on.solve_times.size());  // timings differ run to run
    CHECK(ends.statuses == goes_on.statuses);
    CHECK(ends.lateral_accelerations == goes_on.lateral_accelerations);
    CHECK((ends.final_state.array() == goes_on.final_state.array()).all());
    if (ends.outcome == hlmpc::Outcome::success) {
      ++merges;
      REQUIRE(std::isfinite(goes_on.new_follower_braking));
      CHECK(goes_on.new_follower_braking >= ends.new_follower_braking);
    }
  }
  CHECK(merges > 0);
}

TEST_CASE("reacting flow: bad driver parameters are refused with a message that names them") {
  auto refused = [](const hlmpc::ReactiveFlowSettings& r) {
    auto s = hlmpc::LaneChangeSettings::curriculum(3);
    s.traffic = hlmpc::TrafficModel::reactive;
    s.reactive = r;
    return message_of([&] { s.validate(); });
  };
  hlmpc::ReactiveFlowSettings r;
  r.mix = {0.0, 0.0, 0.0};
  CHECK(refused(r).find("traffic.mix = 0") == 0);
  r = {};
  r.mix[2] = -1.0;
  CHECK(refused(r).find("traffic.mix.closing = -1") == 0);
  r = {};
  r.yielding.time_headway = 0.0;
  CHECK(refused(r).find("traffic.yielding.time_headway = 0") == 0);
  r = {};
  r.ignoring.jam_distance = NAN;
  CHECK(refused(r).find("traffic.ignoring.jam_distance") == 0);
  r = {};
  r.intention_range = -1.0;
  CHECK(refused(r).find("traffic.intention_range") == 0);
  CHECK(message_of([] { hlmpc::from_string<hlmpc::TrafficModel>("react", "--traffic"); }) ==
        "--traffic = \"react\": expected paper or reactive");
}

}  // namespace reactive_flow_tests
