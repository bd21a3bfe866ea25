// The closed-loop controller, the episode runner's outcome classification on hand-built
// scenarios, fallback on injected solver failures, and the evaluation harness.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/atomic_file.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;
using hlmpc::Contact;
using hlmpc::Outcome;

// A scenario written in user code against the Scenario concept: static or constant-speed
// obstacles, a goal, and a rectangular merge region.
class HandBuilt {
 public:
  struct Settings {
    hlmpc::Pose ego{0, 0, 0, 5};
    hlmpc::Pose goal{30, 4, 0, 0};
    std::vector<hlmpc::Obstacle> obstacles;
    double merge_x_lo = 25, merge_x_hi = 35, merge_y = 4;
    double time_limit = 10;
    double road_lo = -2, road_hi = 6;
    Eigen::Vector2d bounds{-1, 5};
    void validate() const {}
  };
  HandBuilt(const Settings& s, std::uint64_t) : s_(s), obstacles_(s.obstacles) {}
  hlmpc::Pose ego_start() const { return s_.ego; }
  Eigen::Vector2d lateral_bounds() const { return s_.bounds; }
  hlmpc::Pose chance() const { return s_.goal; }
  hlmpc::Pose goal() const { return s_.goal; }
  hlmpc::Pose nearest_front_vehicle() const { return {}; }
  void advance(double dt) {
    for (auto& o : obstacles_) o.body.x += o.speed * dt;
    time_ += dt;
  }
  double time() const { return time_; }
  double time_limit() const { return s_.time_limit; }
  Contact contact(const hlmpc::OrientedBox& ego) const {
    for (const auto& o : obstacles_) {
      if (hlmpc::overlaps(ego, o.body)) return Contact::vehicle;
    }
    const auto ey = ego.lateral_extent();
    return ey(0) < s_.road_lo || ey(1) > s_.road_hi ? Contact::road_edge : Contact::none;
  }
  bool merged(const hlmpc::OrientedBox& ego) const {
    return ego.x >= s_.merge_x_lo && ego.x <= s_.merge_x_hi &&
           std::abs(ego.y - s_.merge_y) <= 0.5 && std::abs(ego.heading) <= 0.1;
  }
  std::span<const hlmpc::Obstacle> obstacles() const { return obstacles_; }
  std::span<const double> lane_lines() const { return lines_; }

 private:
  Settings s_;
  std::vector<hlmpc::Obstacle> obstacles_;
  std::vector<double> lines_{-2, 2, 6};
  double time_ = 0;
};
static_assert(hlmpc::Scenario<HandBuilt>);

hlmpc::MpcProblem<Car> problem_for(const HandBuilt::Settings& s) {
  return hlmpc::MpcProblem<Car>(Car{}, hlmpc::mpc_settings_for<HandBuilt, Car>(s));
}

hlmpc::Episode<Car> run(const HandBuilt::Settings& s, bool record = false) {
  hlmpc::StructuredSolver<Car> solver(problem_for(s));
  hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
  HandBuilt scenario(s, 0);
  hlmpc::EpisodeOptions options;
  options.record = record;
  return hlmpc::run_episode(scenario, controller, hlmpc::TrackingTerm<Car>{}, options);
}

// A solver that fails (or throws) on chosen calls, otherwise the structured solver.
struct FlakySolver {
  using Model = Car;
  hlmpc::StructuredSolver<Car> inner;
  std::set<int> failing_calls;
  bool throw_instead = false;
  int calls = 0;
  hlmpc::SolveResult<Car> bad;

  const hlmpc::SolveResult<Car>& solve(const hlmpc::MpcInstance<Car>& in, hlmpc::WarmStart w) {
    if (failing_calls.count(calls++) != 0) {
      if (throw_instead) throw std::runtime_error("injected fault");
      bad = inner.result();
      bad.status = hlmpc::Status::failed;
      bad.u.setConstant(NAN);
      bad.message = "injected failure";
      return bad;
    }
    return inner.solve(in, w);
  }
  void reset() { inner.reset(); }
  const hlmpc::MpcProblem<Car>& problem() const { return inner.problem(); }
};
static_assert(hlmpc::Solver<FlakySolver>);

void check_in_bounds(const hlmpc::Input<Car>& u, const hlmpc::MpcSettings<Car>& s) {
  REQUIRE(u.allFinite());
  CHECK((u.array() >= s.input_lower.array()).all());
  CHECK((u.array() <= s.input_upper.array()).all());
}

}  // namespace

TEST_CASE("outcome: merging with no contact is a success") {
  HandBuilt::Settings s;
  const auto ep = run(s);
  CHECK(ep.outcome == Outcome::success);
  CHECK(ep.duration < s.time_limit);
  CHECK(ep.first_contact == Contact::none);
  CHECK(ep.collision_steps == 0);
  CHECK(ep.fallback_steps == 0);
  CHECK(std::abs(ep.final_state(1) - 4) <= 0.5);
}

TEST_CASE("outcome: a contact makes a collision, and the rollout goes on") {
  HandBuilt::Settings s;
  s.goal = {40, 0, 0, 5};
  s.merge_x_lo = 35;
  s.merge_x_hi = 45;
  s.merge_y = 0;
  s.obstacles.push_back({{15, 0, 0, 4, 2}, 0.0, hlmpc::Obstacle::Kind::front});
  const auto ep = run(s);
  CHECK(ep.outcome == Outcome::collision);  // although it merged afterwards
  CHECK(ep.first_contact == Contact::vehicle);
  CHECK(ep.first_contact_time > 0);
  CHECK(ep.collision_steps > 1);
  CHECK(ep.collision_speed_sq > 0);
  CHECK(ep.final_state(0) > 30);  // drove on through the obstacle
}

TEST_CASE("outcome: neither merged nor touched is a time-out at the limit") {
  HandBuilt::Settings s;
  s.merge_y = 100;  // unreachable
  s.time_limit = 3;
  const auto ep = run(s);
  CHECK(ep.outcome == Outcome::timeout);
  CHECK(ep.duration == doctest::Approx(3.0));
  CHECK(ep.steps == 30);
}

TEST_CASE("outcome: leaving the road is a collision") {
  HandBuilt::Settings s;
  s.bounds = {-1, 12};
  s.goal = {30, 10, 0, 5};
  s.merge_y = 10;
  const auto ep = run(s);
  CHECK(ep.outcome == Outcome::collision);
  CHECK(ep.first_contact == Contact::road_edge);
}

TEST_CASE("the runner rejects MPC road bounds that are not the scenario's") {
  HandBuilt::Settings s;
  hlmpc::StructuredSolver<Car> solver(hlmpc::MpcProblem<Car>{});
  hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
  HandBuilt scenario(s, 0);
  CHECK_THROWS_WITH_AS(hlmpc::run_episode(scenario, controller, hlmpc::TrackingTerm<Car>{}),
                       doctest::Contains("lateral_min"), hlmpc::invalid_argument);
}

TEST_CASE("the episode log records every step") {
  HandBuilt::Settings s;
  const auto ep = run(s, true);
  REQUIRE(ep.log.size() == static_cast<std::size_t>(ep.steps));
  CHECK(ep.log.front().time == 0.0);
  CHECK(ep.log.front().plan.cols() == 51);
  CHECK(ep.log[1].time == doctest::Approx(0.1));
  CHECK(ep.log[1].x == ep.log[1].x);  // finite
  CHECK(ep.solve_times.size() == static_cast<std::size_t>(ep.steps));
}

TEST_CASE("fallback on injected solver failures: shifted plan, then braking, always in bounds") {
  for (bool throws : {false, true}) {
    CAPTURE(throws);
    const hlmpc::MpcProblem<Car> problem;
    FlakySolver solver{hlmpc::StructuredSolver<Car>(problem), {}, throws, 0, {}};
    for (int c = 3; c < 70; ++c) solver.failing_calls.insert(c);
    hlmpc::MpcController<FlakySolver> controller(solver);
    controller.reset();
    hlmpc::MpcInstance<Car> in;
    in.x0 << 0, -2.5, 0, 6, 0, 0;
    in.x_goal << 40, 2.5, 0, 4, 0, 0;
    hlmpc::InputTrajectory<Car> last_plan;
    std::vector<hlmpc::InputSource> sources;
    for (int k = 0; k < 80; ++k) {
      const auto step = controller.control(in);
      if (k == 2) last_plan = solver.inner.result().u;
      check_in_bounds(step.u, problem.settings());
      if (k >= 3 && k < 52) {
        CHECK(step.source == hlmpc::InputSource::shifted_plan);
        CHECK(step.u(1) == doctest::Approx(last_plan(1, k - 2)));
        CHECK(step.u(0) >= last_plan(0, k - 2));  // the plan, or less braking near standstill
        CHECK(step.status == hlmpc::Status::failed);
        CHECK(!step.message.empty());
      }
      sources.push_back(step.source);
      in.u_prev = step.u;
      in.x0 = problem.model().step(in.x0, step.u, 0.1);
      in.t += 0.1;
      REQUIRE(in.x0.allFinite());
      if (step.source != hlmpc::InputSource::mpc) CHECK(in.x0(3) >= -1e-9);  // never reverses
    }
    CHECK(sources[0] == hlmpc::InputSource::mpc);
    CHECK(sources[52] == hlmpc::InputSource::brake);
    CHECK(sources[69] == hlmpc::InputSource::brake);
    CHECK(sources[70] == hlmpc::InputSource::mpc);  // recovers with a cold start
  }
}

TEST_CASE("under rate bounds the fallback steers and brakes no faster than the MPC may") {
  const auto settings =
      hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, hlmpc::Actuation::rate_limited);
  const hlmpc::MpcProblem<Car> problem(Car{}, settings);
  FlakySolver solver{hlmpc::StructuredSolver<Car>(problem), {}, true, 0, {}};
  for (int c = 3; c < 80; ++c) solver.failing_calls.insert(c);
  hlmpc::MpcController<FlakySolver> controller(solver);
  controller.reset();
  hlmpc::MpcInstance<Car> in;
  in.x0 << 0, -2.5, 0.1, 8, 0, 0;  // heading off the lane: the brake also steers back
  in.x_goal << 40, 2.5, 0, 4, 0, 0;
  int braked = 0;
  for (int k = 0; k < 80; ++k) {
    const auto step = controller.control(in);
    check_in_bounds(step.u, settings);
    const hlmpc::Input<Car> rate = (step.u - in.u_prev) / settings.dt;
    CAPTURE(k);
    CHECK((rate.array() <= settings.input_rate_upper.array() + 1e-9).all());
    CHECK((rate.array() >= settings.input_rate_lower.array() - 1e-9).all());
    braked += step.source == hlmpc::InputSource::brake;
    in.u_prev = step.u;
    in.x0 = problem.model().step(in.x0, step.u, 0.1);
    in.t += 0.1;
    REQUIRE(in.x0.allFinite());
  }
  CHECK(braked > 10);
}

TEST_CASE("comfort: steering rates, jerks and bound-to-bound reversals of the applied inputs") {
  const hlmpc::MpcSettings<Car> settings;
  std::vector<hlmpc::Input<Car>> inputs(4);
  inputs[0] << 0.0, 0.0;
  inputs[1] << 1.0, 0.6;   // 0.6 rad in one step: not more than half the 1.2 rad range
  inputs[2] << 1.0, -0.6;  // 1.2 rad: bound to bound
  inputs[3] << -2.0, -0.6;
  hlmpc::TrialRecord rec;
  hlmpc::record_comfort(inputs, settings, rec);
  REQUIRE(rec.steering_rates.size() == 4);
  CHECK(rec.steering_rates[0] == 0.0);
  CHECK(rec.steering_rates[1] == doctest::Approx(6.0));
  CHECK(rec.steering_rates[2] == doctest::Approx(12.0));
  CHECK(rec.steering_rates[3] == 0.0);
  CHECK(rec.jerks[1] == doctest::Approx(10.0));
  CHECK(rec.jerks[3] == doctest::Approx(30.0));
  CHECK(rec.steering_reversals == 1);
  hlmpc::Evaluation ev;
  ev.trials = {rec, rec};
  CHECK(ev.steering_reversals() == 2);
  CHECK(ev.steering_rate_quantile(1.0) == doctest::Approx(12.0));
  CHECK(ev.jerk_quantile(0.0) == 0.0);
}

TEST_CASE("an evaluation with the rate-limited MPC applies only inputs a car can follow") {
  const auto s = hlmpc::LaneChangeSettings::curriculum(3);
  const hlmpc::MpcProblem<Car> paper(Car{},
                                     hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(s));
  const hlmpc::MpcProblem<Car> limited(
      Car{},
      hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(
          s, hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, hlmpc::Actuation::rate_limited)));
  hlmpc::EvaluationOptions eo;
  eo.trials = 4;
  eo.seed = 9;
  eo.threads = 2;
  const hlmpc::HumanExpert expert;
  const auto ev_limited = hlmpc::evaluate<hlmpc::LaneChangeScenario>(
      s, hlmpc::ActiveSetSolver<Car>(limited), expert, eo);
  const auto ev_paper =
      hlmpc::evaluate<hlmpc::LaneChangeScenario>(s, hlmpc::ActiveSetSolver<Car>(paper), expert, eo);
  CHECK(ev_limited.steering_rate_quantile(1.0) <= hlmpc::passenger_car_steering_rate + 1e-6);
  CHECK(ev_limited.jerk_quantile(1.0) <= hlmpc::passenger_car_jerk + 1e-6);
  CHECK(ev_limited.steering_reversals() == 0);
  CHECK(ev_limited.fallback_steps() == 0);
  // The paper's MPC is the one that steers from bound to bound.
  CHECK(ev_paper.steering_rate_quantile(1.0) > 5.0);
}

TEST_CASE("an episode counts the fallback steps of a failing solver") {
  HandBuilt::Settings s;
  FlakySolver solver{hlmpc::StructuredSolver<Car>(problem_for(s)), {5, 6, 7}, false, 0, {}};
  hlmpc::MpcController<FlakySolver> controller(solver);
  HandBuilt scenario(s, 0);
  const auto ep = hlmpc::run_episode(scenario, controller, hlmpc::TrackingTerm<Car>{});
  CHECK(ep.fallback_steps == 3);
  CHECK(ep.statuses[5] == hlmpc::Status::failed);
  CHECK(ep.outcome == Outcome::success);
}

TEST_CASE("the human expert's decision in our weight scaling") {
  hlmpc::LaneChangeScenario s(hlmpc::LaneChangeSettings::curriculum(3), 4);
  const auto z = hlmpc::HumanExpert{}.decide(hlmpc::observe(s, s.ego_start()));
  REQUIRE(z.size() == 13);
  CHECK(z(0) == doctest::Approx(s.chance().x + 6));
  CHECK(z(1) == -2.5);
  CHECK(z(3) == 10);
  CHECK(z(4) == 0.5);
  CHECK(z(12) == 2);
  const auto term = hlmpc::AugmentedLayout::tracking<Car>(z, hlmpc::MpcSettings<Car>{});
  hlmpc::State<Car> effective;
  effective << 25000, 25000, 250, 50, 50, 10;
  CHECK(term.weight_max.isApprox(effective));
}

TEST_CASE("Wilson interval and quantiles") {
  const auto ci = hlmpc::wilson_interval(18, 100);
  CHECK(ci(0) == doctest::Approx(0.1170).epsilon(1e-3));
  CHECK(ci(1) == doctest::Approx(0.2667).epsilon(1e-3));
  const auto zero = hlmpc::wilson_interval(0, 10);
  CHECK(zero(0) == 0.0);
  CHECK(zero(1) == doctest::Approx(0.2775).epsilon(1e-3));
  const auto all = hlmpc::wilson_interval(10, 10);
  CHECK(all(1) == doctest::Approx(1.0));
  std::vector<double> v{4, 1, 3, 2};
  CHECK(hlmpc::quantile(v, 0.5) == doctest::Approx(2.5));
  CHECK(hlmpc::quantile(v, 1.0) == 4);
  std::vector<double> empty;
  CHECK(std::isnan(hlmpc::quantile(empty, 0.5)));
}

TEST_CASE("files are written atomically and a failed write leaves nothing behind") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "hlmpc_atomic_test";
  fs::create_directories(dir);
  const fs::path file = dir / "out.txt";
  hlmpc::write_file_atomically(file, "first\n");
  hlmpc::write_file_atomically(file, "second\n");
  std::ifstream in(file);
  std::stringstream content;
  content << in.rdbuf();
  CHECK(content.str() == "second\n");
  CHECK_THROWS_WITH_AS(hlmpc::write_file_atomically(dir / "missing" / "x.txt", "x"),
                       doctest::Contains("missing"), std::runtime_error);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 1);
  fs::remove_all(dir);
}

TEST_CASE("a moving goal: the runner moves the MPC's goal on at the gap's current speed") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  hlmpc::StructuredSolver<Car> solver(hlmpc::MpcProblem<Car>(
      Car{}, hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(settings)));
  hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
  auto first_plan_end = [&](bool moving) {
    hlmpc::LaneChangeScenario scenario(settings, 4);
    hlmpc::EpisodeOptions options;
    options.record = true;
    options.moving_goal = moving;
    const auto ep = hlmpc::run_episode(scenario, controller, hlmpc::TrackingTerm<Car>{}, options);
    REQUIRE(!ep.log.empty());
    REQUIRE(ep.log.front().chance.speed > 1.0);
    return ep.log.front().plan(0, ep.log.front().plan.cols() - 1);
  };
  const double held = first_plan_end(false);
  const double moving = first_plan_end(true);
  CHECK(moving > held + 1.0);  // the plan follows the gap to where it will be
  CHECK(first_plan_end(true) == moving);
}
